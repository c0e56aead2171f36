"""docs/INTERFACES.md is generated from the code: a change to a topic or a parameter that is not
regenerated into it fails here (run scripts/interfaces_doc)."""

from lrm_nav.interfaces_doc import DOC, render


def test_interfaces_doc_is_up_to_date():
    assert DOC.read_text() == render(), "docs/INTERFACES.md is out of date: run scripts/interfaces_doc"


def test_interfaces_doc_lists_every_parameter_and_topic_of_every_executable():
    from lrm_nav.core.settings import parameters
    from lrm_nav.executables import EXECUTABLES, TOPICS, settings_class

    text = render()
    for name in EXECUTABLES:
        section = text.split(f"### `{name}`")[1].split("### `")[0]
        for p in parameters(settings_class(name)):
            assert f"| `{p.name}` |" in section, (name, p.name)
        for topic in TOPICS[name]:
            assert f"| `{topic.name}` | `{topic.type}` |" in section, (name, topic.name)
