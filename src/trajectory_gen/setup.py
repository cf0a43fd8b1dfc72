from setuptools import find_packages, setup

PACKAGE = 'trajectory_gen'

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
        'Reference profiles (thesis sine, step, quintic step, chirp, '
        'multi-sine) as pure functions of time.'
    ),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'trajectory_gen = vdc_ros_common.entry:trajectory_gen',
    ]},
)
