from setuptools import find_packages, setup

package_name = 'uav_msgs_py'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    # the shipped scenarios, known by name
    package_data={package_name: ['scenarios/*.yaml']},
    zip_safe=True,
    maintainer='UAV Nav Team',
    maintainer_email='team@example.com',
    description='Shared message helpers, topic names, QoS profiles and scenario files for the multi-UAV cellular navigation stack.',
    license='Apache-2.0',
    python_requires='>=3.11',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [],
    },
)
