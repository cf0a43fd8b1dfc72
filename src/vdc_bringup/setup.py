from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'vdc_bringup'

setup(
    name=PACKAGE,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
        ('share/' + PACKAGE + '/config', glob('config/*.yaml')),
        ('share/' + PACKAGE + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Hydraulic VDC maintainers',
    maintainer_email='maintainers@hydraulic-vdc.org',
    description=(
        'Experiments that wire the plant, controllers and trajectories '
        'together: the offline thesis experiment.'
    ),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'recorder = vdc_bringup.recorder_node:main',
        'replay = vdc_bringup.replay_node:main',
        'bag_recover = vdc_bringup.recover:main',
        'analyze = vdc_bringup.analyze:main',
        'demo = vdc_bringup.demo:main',
        'offline = vdc_bringup.offline:main',
        'zn = vdc_bringup.zn:main',
    ]},
)
