from glob import glob

from setuptools import find_packages, setup

package_name = 'prompter_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={'': ['data/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # the shipped robot profiles, so a profile can be named from anywhere
        ('share/' + package_name + '/robot_profiles', sorted(glob('../../robot_profiles/*.yaml'))),
        # the graph's parameters: the switches' defaults and overlays (switches.py reads them)
        ('share/' + package_name + '/config', sorted(glob('../../config/*.yaml'))),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Prompter ROS 2 maintainers',
    maintainer_email='maintainers@prompter-ros2.invalid',
    description='Vocabulary, robot profiles and their validation, camera geometry, message/numpy conversions.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'prompter-profile-check = prompter_common.profile_check:main',
            'prompter-wait-nodes = prompter_common.ros.wait_nodes:main',
        ],
    },
)
