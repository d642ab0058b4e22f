# The docs site: `mkdocs build --strict` (warnings are errors) writes it to site/.
site_name: airl-wrappers
site_description: >-
  Adversarial Inverse Reinforcement Learning (AIRL) as a Stable-Baselines3 callback and a
  Gymnasium reward wrapper.
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

nav:
  - Getting started: index.md
  - Concepts: math.md
  - API reference:
      - Overview: api.md
      - From the docstrings: reference.md
  - Tutorials:
      - tutorials.md
      - Command line: cli.md
      - Tabular MDP: tabular.md
      - Transfer environments: envs.md
  - Results: results.md
  - Reliability:
      - Scale-out and rl-zoo3: scaleout.md
      - Bad inputs and their messages: bad_inputs.md
      - Mutation testing: mutation.md
  - FAQ: faq.md

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          # The package is imported from the checkout, not from an installed copy.
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            members_order: source
            filters: ["!^_"]
            heading_level: 2

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

validation:
  # Links to a page or anchor that does not exist are warnings, so --strict fails on them.
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
  omitted_files: info
