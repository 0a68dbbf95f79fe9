site_name: gsp_jax
site_description: Differentiable, batched kinematics and dynamics of the Gough-Stewart platform, on JAX
docs_dir: docs
strict: true
exclude_docs: |
  hooks.py
hooks:
  - docs/hooks.py
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle: { icon: material/brightness-7, name: Dark mode }
    - scheme: slate
      toggle: { icon: material/brightness-4, name: Light mode }
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.arithmatex:
      generic: true
extra_javascript:
  - https://unpkg.com/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocs-jupyter:
      execute: false
      include_source: true
      ignore_h1_titles: true
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false
              warn_unknown_params: false  # 'a, b: ...' entries document two at once
            show_root_heading: true
            show_root_full_path: false
            show_source: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            heading_level: 2
            filters: ["!^_"]
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Conventions: conventions.md
  - The paper's example: paper.md
  - User guide:
      - Forces and singularities: forces.md
      - Trajectories, sweeps and sizing: sweeps.md
      - Command line: cli.md
      - Design optimisation: design.md
      - Jacobian checking: jacobians.md
      - Legs, friction, drives, stiffness, dynamics: dynamics.md
      - Calibration and tolerances: calibration.md
      - Rotary (servo) platforms: rotary.md
      - Reachability and the datasheet: reach.md
      - The machine in MuJoCo: mujoco.md
  - Notebooks:
      - The paper's example: notebooks/paper_example.ipynb
      - Trajectory sweeps: notebooks/trajectory_sweep.ipynb
      - Design optimisation: notebooks/design_optimisation.ipynb
      - Jacobian cross-check: notebooks/jacobian_crosscheck.ipynb
      - Legs, friction and drives: notebooks/legs_friction_drives.ipynb
      - Calibration and tolerances: notebooks/calibration.ipynb
      - A desktop servo hexapod: notebooks/rotary_servo_platform.ipynb
  - Validation: validation.md
  - Performance: performance.md
  - Reference:
      - Command line: cli-reference.md
      - Platform and kinematics: api/platform.md
      - Rotations and poses: api/poses.md
      - Actuator forces: api/forces.md
      - Legs, friction, drives, dynamics: api/dynamics.md
      - Trajectories, sweeps and sizing: api/trajectories.md
      - Design optimisation: api/design.md
      - Jacobian checking: api/jacobians.md
      - Calibration and tolerances: api/calibration.md
      - Reachability and the datasheet: api/reach.md
      - MuJoCo export: api/mjcf.md
      - Files: api/files.md
      - The paper's example: api/paper.md
      - Plotting: api/plotting.md
  - Development: development.md
  - Changelog: changelog.md
