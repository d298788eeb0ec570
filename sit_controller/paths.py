"""Where the package's configuration files are, in a source checkout and in an install.

A source checkout (or an editable / colcon --symlink-install) has `config/` beside the package,
next to package.xml. An install (colcon build, pip install) has them where setup.py's data_files
put them: `<prefix>/share/sit_controller/config`, the prefix being the directory that holds
`lib/pythonX.Y/site-packages/sit_controller`; that prefix is found by walking up from this file,
so that the config found is the one installed with this code, whatever the sourced workspaces.
"""
from __future__ import annotations

from pathlib import Path

PACKAGE_NAME = 'sit_controller'
_PACKAGE_DIR = Path(__file__).resolve().parent


def config_dir(package_dir: Path = _PACKAGE_DIR) -> Path:
    """The directory of the parameter files and experiments/ (FileNotFoundError naming where it looked)."""
    checkout = package_dir.parent
    if (checkout / 'package.xml').is_file() and (checkout / 'config').is_dir():
        return checkout / 'config'
    looked = [checkout / 'config']
    for prefix in package_dir.parents:
        share = prefix / 'share' / PACKAGE_NAME / 'config'
        if share.is_dir():
            return share
        looked.append(share)
    raise FileNotFoundError(f'no {PACKAGE_NAME} config directory: not a source checkout ({looked[0]}) and no '
                            f'share/{PACKAGE_NAME}/config above {package_dir} (is the package installed?)')
