"""The scenario: its typed dataclasses (`schema`), the soil it stands on, the realism options and
the YAML checks. It imports the layers below `diagrams`, never another room of `diagrams`. The
named scenarios themselves are YAML data in `diagrams/scenarios/`."""
