"""sit_controller.paths.config_dir: the checkout's config/, else the install's share/sit_controller/config
(test_ros_package.py checks it on a real setup.py install and colcon build)."""
from pathlib import Path

import pytest

from sit_controller.paths import config_dir

ROOT = Path(__file__).resolve().parents[1]


def test_a_source_checkout_uses_its_config_directory():
    assert config_dir() == ROOT / 'config'
    assert (config_dir() / 'controller_joint_space.yaml').is_file()


def test_an_install_uses_the_share_directory_of_its_prefix(tmp_path):
    package = tmp_path / 'lib' / 'python3.12' / 'site-packages' / 'sit_controller'
    package.mkdir(parents=True)
    (package.parent / 'config').mkdir()                  # a stray site-packages/config is not ours
    share = tmp_path / 'share' / 'sit_controller' / 'config'
    share.mkdir(parents=True)
    assert config_dir(package) == share


def test_no_config_anywhere_says_where_it_looked(tmp_path):
    package = tmp_path / 'lib' / 'python3.12' / 'site-packages' / 'sit_controller'
    package.mkdir(parents=True)
    with pytest.raises(FileNotFoundError, match='share/sit_controller/config above'):
        config_dir(package)
