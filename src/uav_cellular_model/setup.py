from setuptools import find_packages, setup

package_name = 'uav_cellular_model'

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
    description='Cellular (ground base station) connectivity model for UAVs: antenna patterns, path loss, SINR and coverage maps.',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'uav-coverage = uav_cellular_model.coverage_cli:main',
            'uav-scenario = uav_cellular_model.scenario_cli:main',
            'cellular_node = uav_cellular_model.cellular_node:main',
        ],
    },
)
