from setuptools import find_packages, setup

PACKAGE = 'vdc_hardware_bridge'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Hydraulic VDC maintainers',
    maintainer_email='maintainers@hydraulic-vdc.org',
    description=(
        'Hardware bridge to a real-time I/O target over UDP (lifecycle node), and a target '
        'emulator running the plant model behind the same protocol.'
    ),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'hardware_bridge = vdc_ros_common.entry:hardware_bridge',
        'rig_emulator = vdc_hardware_bridge.emulator:main',
    ]},
)
