from setuptools import find_packages, setup

PACKAGE = 'vdc_experiments'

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
    description='Experiments without ROS: closed loop, offline, Z-N, metrics, analysis',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'analyze = vdc_experiments.analyze:main',
        'offline = vdc_experiments.offline:main',
        'zn = vdc_experiments.zn:main',
    ]},
)
