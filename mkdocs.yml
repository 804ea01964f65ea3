site_name: qauv-fmi
site_description: The quadrotor-like AUV of Cheng et al. (JMSE 2025) and its trajectory-tracking controller as FMI 2.0 co-simulation FMUs
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
  palette:
    primary: blue grey

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences:
      custom_fences:  # docs/architecture.md's diagram, drawn by the theme's mermaid
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

hooks:
  - mkdocs_hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [build/api-src]  # laid out by mkdocs_hooks.py
          options:
            docstring_style: numpy
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Python API guide: python-api.md
  - Commands: commands.md
  - System files and results: system-files.md
  - The FMUs: fmus.md
  - The FMU binding: binding.md
  - "FMI 3.0 and OMSimulator": fmi3.md
  - Model Exchange: model-exchange.md
  - "Standalone FMUs: their own Python": standalone.md
  - "External tools: fmuCheck, fmusim, free-threaded CPython": compliance.md
  - Campaigns on Dask: campaigns.md
  - "ROS 2 recordings and the animation": ros2.md
  - Robustness and the physical limit: robustness.md
  - "Sensing: sensors, navigation filter, the loop under sensing": sensing.md
  - "The navigation filter: derivation and consistency": navigation.md
  - "Controllers: contract, league, baseline, your own": controllers.md
  - "Hardware in the loop: real time, the bridge FMU": hardware-in-the-loop.md
  - Model: model.md
  - Validation: validation.md
  - Linearisation: linearization.md
  - Performance: performance.md
  - Changelog: changelog.md
  - Architecture: architecture.md
  - Contributing: contributing.md
  - API reference:
      - api/index.md
      - api/plant.md
      - api/controller.md
      - api/ocean.md
      - api/sensing.md
      - api/fmus.md
      - api/engine.md
      - api/formats.md
      - api/studies.md
      - api/commands.md
