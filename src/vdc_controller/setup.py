from setuptools import find_packages, setup

PACKAGE = 'vdc_controller'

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
        'Virtual decomposition control with an adaptive backlash inverse (Tao '
        'and Kokotovic), and the Ziegler-Nichols PID baseline.'
    ),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'vdc_controller = vdc_ros_common.entry:vdc_controller',
    ]},
)
