site_name: mplog
site_description: Learn how a mobile robot really moves from its logs, plan with those motions, verify the plans in simulation under faults.
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            show_root_heading: true
            members_order: source
            docstring_style: sphinx
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials:
      - "A real robot, from its bag to a verified plan": tutorial-real-robot.md
  - Stages:
      - Reading bags: reading-bags.md
      - Extraction: extraction.md
      - Primitives and libraries: primitives.md
      - Planning: planning.md
      - Simulation and faults: simulation.md
      - Faults that change during a run: faults.md
      - "Terrain: ramps and floor patches": terrain.md
      - Synthesized logs: synth.md
      - Verification: verification.md
      - Adaptive navigation: navigation.md
      - Adaptation that earns its place: adaptation.md
      - "Baselines: move_base + DWA": baselines.md
      - "Baselines: Nav2 MPPI": mppi.md
      - Reports: reports.md
      - "Fleets: many logs on Dask": fleet.md
      - Experiments: experiments.md
  - Reference:
      - File formats: formats.md
      - Python API: api.md
      - Benchmarks: benchmarks.md
      - Experiment results: results.md
      - Differences from the paper: paper.md
      - Development: development.md
