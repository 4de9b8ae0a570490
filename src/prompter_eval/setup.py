from setuptools import find_packages, setup

package_name = 'prompter_eval'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='Prompter ROS 2 maintainers',
    maintainer_email='maintainers@prompter-ros2.invalid',
    description='Evaluation: the benchmark over the graph, the in-process runner, comparisons, recordings, module benches.',
    license='MIT',
    entry_points={
        'console_scripts': [
            'prompter-benchmark = prompter_eval.benchmark:main',
            'prompter-benchmark-compare = prompter_eval.compare:main',
            'prompter-run-episode = prompter_eval.run_episode:main',
            'prompter-inprocess = prompter_eval.inprocess:main',
            'prompter-plan-bench = prompter_eval.plan_bench:main',
            'prompter-map-bench = prompter_eval.map_bench:main',
            'prompter-vision-map = prompter_eval.vision_map:main',
            'prompter-depth-frame = prompter_eval.depth_frame:main',
            'prompter-map-agreement = prompter_eval.map_agreement:main',
            'prompter-collocation-analysis = prompter_eval.collocation_analysis:main',
            'prompter-placement-statistics = prompter_eval.placement_statistics:main',
            'prompter-feasible = prompter_eval.feasible_count:main',
            'prompter-fault-drill = prompter_eval.fault_drill:main',
            'prompter-tf-picture = prompter_eval.tf_picture:main',
            'prompter-fuzz = prompter_eval.fuzz:main',
            'prompter-graph-profile = prompter_eval.graph_profile:main',
            'prompter-load-test = prompter_eval.load_test:main',
        ],
    },
)
