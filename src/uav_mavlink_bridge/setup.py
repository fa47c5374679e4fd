from setuptools import find_packages, setup

package_name = 'uav_mavlink_bridge'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['pymavlink'],
    zip_safe=True,
    maintainer='UAV Nav Team',
    maintainer_email='team@example.com',
    description='MAVLink autopilot bridge in place of the simulator, and a MAVLink vehicle emulator.',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'mavlink_bridge = uav_mavlink_bridge.bridge_node:main',
            'mavlink_vehicle_emulator = uav_mavlink_bridge.emulator_cli:main',
        ],
    },
)
