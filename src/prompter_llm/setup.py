from setuptools import find_packages, setup

package_name = 'prompter_llm'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={'': ['data/*', 'data/cache/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Prompter ROS 2 maintainers',
    maintainer_email='maintainers@prompter-ros2.invalid',
    description='Collocation probabilities p(target | landmark) read off a pretrained language model by prompting.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'collocation = prompter_llm.collocation_node:main',
            'prompter-collocation-matrix = prompter_llm.matrix:main',
        ],
    },
)
