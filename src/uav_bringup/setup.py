from glob import glob

from setuptools import find_packages, setup

package_name = 'uav_bringup'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    package_data={package_name: ['fastdds_profiles.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/rviz', glob('rviz/*.rviz')),
    ],
    zip_safe=True,
    maintainer='UAV Nav Team',
    maintainer_email='team@example.com',
    description='Bringup: the launch plan, the uav-launch launcher, the launch file, parameters file and RViz configuration of the stack.',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={'console_scripts': [
        'uav-launch = uav_bringup.cli:main',
        'launch = uav_bringup.cli:main',  # ros2 run uav_bringup launch
    ]},
)
