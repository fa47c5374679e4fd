from setuptools import find_packages, setup

package_name = 'uav_sim_world'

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
    description='Multi-UAV simulation world: the batched core, case generators, metrics and the world-simulator node.',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'sim_world_node = uav_sim_world.sim_world_node:main',
            'referee_node = uav_sim_world.referee_node:main',
        ],
    },
)
