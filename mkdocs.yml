site_name: modbot-gym
site_description: >-
  The 20 modular robots of a controller-comparison paper as Gymnasium environments in
  MuJoCo, with CPG/ANN + RevDE, CMA-ES and PPO baselines and the paper's study run again.
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false

theme:
  name: material
  font: false  # system fonts: the site loads nothing from elsewhere
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

hooks:
  - docs_hooks/cli_reference.py
  - docs_hooks/sphinx_roles.py
  - docs_hooks/robot_results.py
  - docs_hooks/search_scope.py

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite

validation:
  nav:
    omitted_files: info
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: info
    unrecognized_links: info

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Environments:
      - Bodies, spaces, physics: environments.md
      - Vector environments: vector.md
      - The paper's set-up as its code ran it: paper-setup.md
      - Convergence of the physics: convergence.md
      - New test suites: suites.md
  - Learners:
      - Learners in Python: learners.md
      - Training from the command line: training.md
  - Command lines: cli.md
  - The study:
      - The comparison study: study.md
      - The paper's study: paper-study.md
      - The paper's study in its own set-up: as-run-study.md
      - Robot by robot: robots.md
      - A gallery of gaits: gallery.md
      - Every run, replayed: replays.md
      - Does the physics preset change the verdict?: preset-check.md
      - The report: study/report.md
      - The reduced study's report: reduced_study/report.md
  - Performance: performance.md
  - Reliability: reliability.md
  - API reference:
      - modbot_gym: api/modbot_gym.md
      - baselines: api/baselines.md
      - zoo: api/zoo.md
  - Layout of the code: layout.md
