from setuptools import find_packages, setup

package_name = 'uav_nav_policy'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    # the shipped models: weights (.pt, .npz), their cards, metadata and training logs
    package_data={package_name: ['models/*']},
    zip_safe=True,
    maintainer='UAV Nav Team',
    maintainer_email='team@example.com',
    description='Connectivity-aware multi-UAV navigation policies (ORCA baseline and learned policies).',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'policy_node = uav_nav_policy.node.policy_node:main',
            'policy_container = uav_nav_policy.node.policy_container:main',
        ],
    },
)
