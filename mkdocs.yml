site_name: purl-gym
site_description: Gymnasium environments, the PURL-II paper's planner and controllers, and performance measures for the PURL-II mobile manipulator
docs_dir: docs
site_dir: build/site  # build/ is ignored by git
strict: true
theme:
  name: material
  font: false  # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - toc.integrate
    - content.code.copy
  palette:
    primary: blue grey
extra_css:
  - stylesheets/extra.css
  - assets/katex/katex.min.css
# The formulas: pymdownx.arithmatex marks them, the vendored KaTeX (docs/assets/katex/SOURCE.txt)
# renders them in the browser; no CDN.
extra_javascript:
  - assets/katex/katex.min.js
  - assets/katex/contrib/auto-render.min.js
  - javascripts/katex.js
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
  make_media.py
  screenshots.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - tables
  - attr_list
  - md_in_html
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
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
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]
nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Environments:
      - envs/index.md
  - Robot and kinematics: robot.md
  - Planner and controllers: planner.md
  - Performance measures: measures.md
  - Learners and the benchmark: learners.md
  - Robustness: robustness.md
  - Performance: performance.md
  - Command line: cli.md
  - The papers:
      - PURL-II paper: papers/purl2.md
      - Measures paper: papers/measures.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - Environments: api/envs.md
      - Tasks and rewards: api/tasks.md
      - Robot and kinematics: api/robot.md
      - Measures: api/metrics.md
      - Planner and policies: api/agents.md
