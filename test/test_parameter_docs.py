"""docs/parameters.md is what `python -m sit_controller.parameter_docs` generates from the tables now."""
from pathlib import Path

from sim_bridge.params import BRIDGE_PARAMETERS
from sit_controller import parameter_docs
from sit_controller.core.parameters import PARAMETERS
from sit_controller.ros.parameters.tables import CONTROLLER_NODE_PARAMETERS, GUARD_PARAMETERS

DOCS = Path(__file__).resolve().parents[1] / 'docs' / 'parameters.md'


def test_docs_parameters_md_is_the_generated_reference():
    assert DOCS.read_text() == parameter_docs.document(), (
        'docs/parameters.md is stale: run `python -m sit_controller.parameter_docs > docs/parameters.md`')


def test_every_parameter_of_every_table_has_one_row():
    text = parameter_docs.document()
    for spec in PARAMETERS + CONTROLLER_NODE_PARAMETERS + BRIDGE_PARAMETERS:
        assert f'| `{spec.name}` |' in text, spec.name


def test_the_command_guard_has_a_table_of_its_own():
    section = parameter_docs.document().split('## Command guard (`command_guard`)', 1)[1].split('\n## ', 1)[0]
    rows = [line for line in section.splitlines() if line.startswith('| `')]
    assert [row.split('`')[1] for row in rows] == [spec.name for spec in GUARD_PARAMETERS]


def test_law_descriptions_are_one_sentence():
    for spec in PARAMETERS:
        body = spec.description.rstrip('.')
        assert spec.description.endswith('.') and '. ' not in body, spec.name


def test_a_law_parameters_rationale_is_kept_apart_from_its_description():
    alpha = next(s for s in PARAMETERS if s.name == 'gains.alpha')
    assert 'docs/theory.md' in alpha.rationale and 'docs/theory.md' not in alpha.description


def test_a_table_cell_escapes_the_pipe_of_a_norm():
    row = parameter_docs.table([s for s in PARAMETERS if s.name == 'gains.omega']).splitlines()[2]
    assert row.count(' | ') == 6 and r'\|zeta\|' in row
