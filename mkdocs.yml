site_name: xec_nlp
site_description: Elastocapillary adhesion of soft gel microspheres (TEA and XEC models) as CasADi NLPs solved by IPOPT
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
nav:
  - Home: index.md
  - User guide:
      - Commands: guide/commands.md
      - Command reference: guide/command-reference.md
      - Solving and sweeping from Python: guide/python.md
      - Fitting images, fields and populations: guide/fitting.md
  - Model and physics:
      - The model: physics/model.md
      - Limits and checks: physics/limits.md
      - Extending the model: physics/extensions.md
      - How the solver is built: physics/methods.md
  - Accuracy and speed:
      - Accuracy and stability: performance/accuracy.md
      - Speed: performance/speed.md
      - IPOPT options: performance/options.md
      - Fitting accuracy: performance/fitting.md
  - API reference:
      - Overview: api/index.md
      - Model: api/model.md
      - Transcriptions: api/transcribe.md
      - Solvers: api/solve.md
      - Analyses: api/analyse.md
      - Measurement: api/measure.md
      - Outputs, figures, utilities: api/utilities.md
  - Contributing: contributing.md
  - Changelog: changelog.md
not_in_nav: |
  accuracy/error_vs_time.md
  stability/stability.md
hooks:
  - docs/hooks.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            members_order: source
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            show_if_no_docstring: false
            merge_init_into_class: true
            separate_signature: true
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [docs]
      check_paths: true
exclude_docs: |
  hooks.py
  generated/
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
