"""ament_python package definition for sit_controller (also installable with pip)."""
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE_NAME = 'sit_controller'
HERE = Path(__file__).parent


def _files(folder: str, pattern: str = '*') -> list[str]:
    return sorted(str(p) for p in (HERE / folder).glob(pattern) if p.is_file())


setup(
    name=PACKAGE_NAME,
    version='0.1.0',
    packages=find_packages(include=['sit_controller', 'sit_controller.*', 'sim_bridge', 'sim_bridge.*']),
    package_data={'sit_controller': ['models/*.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE_NAME]),
        ('share/' + PACKAGE_NAME, ['package.xml']),
        ('share/' + PACKAGE_NAME + '/config', _files('config', '*.yaml')),
        ('share/' + PACKAGE_NAME + '/config/experiments', _files('config/experiments', '*.yaml')),
        ('share/' + PACKAGE_NAME + '/config/sweeps', _files('config/sweeps', '*.yaml')),
        ('share/' + PACKAGE_NAME + '/config/foxglove', _files('config/foxglove', '*.json')),
        ('share/' + PACKAGE_NAME + '/models', _files('sit_controller/models', '*.xml')),
        ('share/' + PACKAGE_NAME + '/launch', _files('launch', '*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='sit_controller developers',
    maintainer_email='dev@sit-controller.invalid',
    description='SIT-constrained adaptive barrier torque controller for the Franka Research 3',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'sit-experiment = sit_controller.experiment.cli:main',
            'controller_node = sit_controller.ros.controller_node:main',
            'sit-controller = sit_controller.ros.controller_node:main',
            'sim_bridge = sim_bridge.bridge_node:main',
            'sit-sim-bridge = sim_bridge.bridge_node:main',
            'command_guard = sit_controller.ros.command_guard:main',
            'sit-command-guard = sit_controller.ros.command_guard:main',
            'sit-compare = sit_controller.experiment.compare:main',
            'sit-sweep = sit_controller.experiment.sweep_cli:main',
            'sit-record = sit_controller.bag.record:main',
            'sit-replay = sit_controller.bag.replay:main',
            'sit-bag-repair = sit_controller.bag.repair:main',
            'sit-plot = sit_controller.bag.plot:main',
            'sit-bench = sit_controller.bench.cli:main',
            'foxglove_relay = sit_controller.ros.foxglove_relay:main',
            'sit-foxglove = sit_controller.ros.foxglove_relay:main',
        ],
    },
)
