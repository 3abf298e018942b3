site_name: grainstress
site_description: >-
  Stress propagation and force fluctuations in granular packings, with the models of
  Claudin, Bouchaud, Cates & Wittmer, Phys. Rev. E 57, 4441 (1998)
docs_dir: docs
site_dir: site
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
hooks:
  - docs/hooks/pages.py
exclude_docs: |
  hooks/
  tutorials/conftest.py
  .ipynb_checkpoints/
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            extensions:
              - docs/hooks/griffe_rest.py:RestToMarkdown
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            heading_level: 2
            filters: ["!^_"]
            separate_signature: true
            show_signature_annotations: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Command line: cli.md
  - Scenes:
      - Writing a scene: scenes/index.md
      - Scene schema: scenes/schema.md
  - Results files: results.md
  - Parameter sweeps: sweeps.md
  - Tutorials:
      - tutorials/index.md
      - The q-model tail: tutorials/q-model-tail.md
      - "Three-leg model: negative forces": tutorials/three-leg-negative-forces.md
      - A sweep of the disorder: tutorials/sweep-disorder.md
  - The paper's figures: report/report.md
  - Theory notes: theory.md
  - Equation numbers: equations.md
  - Backends and performance: performance.md
  - Code layout and contributing: contributing.md
  - API reference:
      - api/index.md
      - Scenes: api/scene.md
      - Runs and results: api/runs.md
      - Sweeps: api/sweep.md
      - Observables: api/observables.md
      - Plots and comparison: api/plot.md
      - Theory: api/theory.md
