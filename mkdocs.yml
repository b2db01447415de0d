site_name: agclab
site_description: Automatic generation control (load-frequency control) of interconnected power systems
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    primary: indigo
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: !relative $config_dir
      check_paths: true
  - pymdownx.highlight
  - pymdownx.inlinehilite
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: false
            separate_signature: false
            filters: ["!^_"]
            heading_level: 2
hooks:
  - docs/hooks/generated.py
exclude_docs: |
  hooks/
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - System descriptions (TOML): toml.md
      - Command line: cli.md
      - Components: components.md
      - Tuning: tuning.md
      - Verdicts (stable, settled, the knee): verdicts.md
      - Robustness: robustness.md
      - Plants and linear analysis: nonlinear.md
      - FACTS devices: facts.md
      - NERC standards (CPS1, CPS2, BAAL): standards.md
      - The network check (ANDES): network.md
      - Sampled AGC and regulation hours: sampled-agc.md
  - The reproduce report:
      - agclab reproduce: report.md
      - The study specification: seed-study.md
      - agclab catalogue-study: catalogue-study.md
      - agclab standards-study: standards-study.md
      - The full study: full-study.md
  - Development:
      - Architecture: architecture.md
      - Testing: testing.md
      - Benchmarks: benchmarks.md
  - API reference:
      - api/index.md
      - agclab.simulate: api/simulate.md
      - Systems and loads: api/model.md
      - Components: api/components.md
      - Tuning: api/tuning.md
      - Robustness and linear analysis: api/analysis.md
      - Reproduce and reports: api/reproduce.md
      - Errors: api/errors.md
