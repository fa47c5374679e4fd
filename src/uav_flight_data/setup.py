from setuptools import find_packages, setup

package_name = 'uav_flight_data'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    zip_safe=True,
    maintainer='UAV Nav Team',
    maintainer_email='team@example.com',
    description='Flight recording (rosbag2, MCAP) and bag analysis: flight_recorder, uav-analyze.',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'flight_recorder = uav_flight_data.recorder_node:main',
            'uav-analyze = uav_flight_data.analyze_cli:main',
        ],
    },
)
