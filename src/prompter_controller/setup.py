from setuptools import find_packages, setup

package_name = 'prompter_controller'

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
    description='The Prompter policy: planner selection, navigation with obstacle inflation, local adjustment, semantic search.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'controller = prompter_controller.controller_node:main',
        ],
    },
)
