from setuptools import find_packages, setup

package_name = 'prompter_sim_bridge'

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
    description="The pybullet household with ALFRED's rules, its scene sources and metrics, and the sim_bridge node.",
    license='MIT',
    entry_points={
        'console_scripts': [
            'sim_bridge = prompter_sim_bridge.sim_bridge_node:main',
            'prompter-sim-replay = prompter_sim_bridge.alfred.replay:main',
            'prompter-sim-check-floorplans = prompter_sim_bridge.alfred.check:main',
            'prompter-sim-bench = prompter_sim_bridge.bench:main',
            'prompter-sim-show = prompter_sim_bridge.show:main',
            'prompter-sim-episodes = prompter_sim_bridge.list_episodes:main',
            'prompter-vision-dataset = prompter_sim_bridge.vision_dataset:main',
        ],
    },
)
