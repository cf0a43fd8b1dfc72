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
        ('share/' + PACKAGE + '/config',
         glob('config/*.yaml') + glob('config/*.xml') + ['config/dds.env']),
        ('share/' + PACKAGE + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Hydraulic VDC maintainers',
    maintainer_email='maintainers@hydraulic-vdc.org',
    description=(
        'Bring-up of the node graph: the launch file, the graph launcher and the demo '
        '(the thesis experiment on the node graph, recorded to bags).'
    ),
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={'console_scripts': [
        'demo = vdc_bringup.demo:main',
        'lockstep_composed = vdc_ros_common.entry:lockstep_composed',
    ]},
)
