from setuptools import find_packages, setup

PACKAGE = 'vdc_bags'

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
    description='Bag tools: bag I/O without ROS, recorder and replay nodes, recover',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'recorder = vdc_ros_common.entry:recorder',
        'replay = vdc_ros_common.entry:replay',
        'bag_recover = vdc_bags.recover:main',
        'bag_tf = vdc_bags.tf_bag:main',
    ]},
)
