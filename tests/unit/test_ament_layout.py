"""The workspace has the layout `ros2 run` needs, and catkin_pkg accepts it."""

from __future__ import annotations

import os

import pytest
from catkin_pkg.package import parse_package
from helpers import REPO_ROOT

from rlv_common.resolve import ExecutableNotFound, executable_path

PACKAGES = ('rlv_common', 'rlv_plant', 'rlv_guidance', 'rlv_controller', 'rlv_recording',
            'rlv_sil', 'rlv_experiments', 'rlv_analysis')
EXECUTABLES = [('rlv_plant', 'plant_node'), ('rlv_guidance', 'guidance_node'),
               ('rlv_controller', 'controller_node'), ('rlv_recording', 'recorder'),
               ('rlv_recording', 'replay'), ('rlv_sil', 'sil'), ('rlv_sil', 'composed'),
               ('rlv_experiments', 'campaign'), ('rlv_experiments', 'reproduce'),
               ('rlv_analysis', 'report')]


@pytest.mark.parametrize('package,executable', EXECUTABLES)
def test_ament_index_resolves_executable(package, executable):
    path = executable_path(package, executable)
    assert path.endswith(os.path.join('lib', package, executable))
    assert os.access(path, os.X_OK)


def test_unknown_executable_is_a_clear_error():
    with pytest.raises(ExecutableNotFound, match="no executable 'nope'.*plant_node"):
        executable_path('rlv_plant', 'nope')
    with pytest.raises(ExecutableNotFound, match='not found in the ament index'):
        executable_path('no_such_package', 'x')


@pytest.mark.parametrize('package', PACKAGES)
def test_package_xml_is_ament_python_format_3(package):
    manifest = parse_package(os.path.join(REPO_ROOT, 'ros2_ws', 'src', package))
    assert manifest.package_format == 3
    assert manifest.get_build_type() == 'ament_python'
    assert all(m.email and '@' in m.email for m in manifest.maintainers)
    assert any(dep.name == 'rclpy' for dep in manifest.exec_depends)


@pytest.mark.parametrize('package', PACKAGES)
def test_setup_cfg_installs_scripts_where_ros2_run_looks(package):
    with open(os.path.join(REPO_ROOT, 'ros2_ws', 'src', package, 'setup.cfg')) as handle:
        assert f'install_scripts=$base/lib/{package}' in handle.read()
