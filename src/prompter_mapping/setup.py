from setuptools import find_packages, setup

package_name = 'prompter_mapping'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={'': ['data/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Prompter ROS 2 maintainers',
    maintainer_email='maintainers@prompter-ros2.invalid',
    description='The semantic map: depth and instances projected through the camera pose, accumulated per class.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'semantic_map = prompter_mapping.semantic_map_node:main',
        ],
    },
)
