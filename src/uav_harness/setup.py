from setuptools import find_packages, setup

package_name = 'uav_harness'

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
    description='Evaluation and training harness: flies navigators in the batched world (uav-eval, uav-train).',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'uav-eval = uav_harness.eval_cli:main',
            'uav-train = uav_harness.train_cli:main',
            'uav-adapt = uav_harness.adapt_cli:main',
            'uav-export = uav_harness.export_cli:main',
        ],
    },
)
