"""The scenario: its typed dataclasses (`schema`), the soil it stands on, the realism options (the
YAML checks are `models.yaml_files`'). It imports the layers below `diagrams`, never another room of `diagrams`. The
named scenarios themselves are YAML data in `diagrams/scenarios/`."""
