from setuptools import find_packages, setup

package_name = 'prompter_perception'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={'': ['data/*', 'data/language/*', 'data/vision/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Prompter ROS 2 maintainers',
    maintainer_email='maintainers@prompter-ros2.invalid',
    description='Instruction parsing (language) and vision (gt, noisy, learned) with their nodes.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'language = prompter_perception.language_node:main',
            'vision = prompter_perception.vision_node:main',
            'prompter-language-train = prompter_perception.language.train:main',
            'prompter-language-eval = prompter_perception.language.evaluate:main',
            'prompter-language-parse = prompter_perception.language.parser:main',
            'prompter-language-refusal = prompter_perception.language.foreign:main',
            'prompter-vision-train = prompter_perception.vision.train:main',
            'prompter-vision-eval = prompter_perception.vision.evaluate:main',
        ],
    },
)
