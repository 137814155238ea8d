# The documentation site: `make docs` builds it into site/ with --strict (a warning fails the build).
site_name: twor-sym
site_description: Symbolic kinematics and dynamics of robot arms, generated into fast NumPy, CasADi and C functions.
repo_url: https://github.com/twor-sym/twor-sym
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Tutorials:
      - The paper's arm in Python: tutorials/paper-arm.md
      - The paper's study: tutorials/paper-study.md
      - Your arm from a description file: tutorials/your-arm.md
      - Inverse kinematics: tutorials/ik.md
      - Optimal motions and the workspace map: tutorials/planning.md
      - Identification: tutorials/identification.md
      - Verification against Pinocchio and MuJoCo: tutorials/verification.md
      - The arm in 3-D: tutorials/view.md
  - How the derivation works: derivation.md
  - How twor-sym is built: architecture.md
  - Errors, validation and your files: errors.md
  - API reference: api.md
  - Performance: performance.md
hooks:
  - docs/hooks.py
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
exclude_docs: |
  bench-record.md
  hooks.py
  screenshots.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            heading_level: 3
