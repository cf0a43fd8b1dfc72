from setuptools import find_packages, setup

PACKAGE = 'hydraulic_plant_sim'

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
        'Physical model of the helical-spline hydraulic rotary actuator (Eckart '
        'E3.150-360, Rexroth 4WRPEH) with backlash, and its simulator.'
    ),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'plant_sim = vdc_ros_common.entry:plant_sim',
    ]},
)
