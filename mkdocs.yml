# The documentation site: `mkdocs build --strict` (CI) or `mkdocs serve` (live preview).
#
# Why MkDocs rather than Sphinx: the project's prose (README, docs/*.md) is Markdown already and
# stays readable on GitHub as it is; MkDocs builds it without a conversion to reStructuredText,
# mkdocs-material gives search and navigation with no theme work, and mkdocstrings' python
# handler reads the Google-style docstrings statically with griffe, so building the API
# reference imports neither MuJoCo nor torch and runs in seconds. What Sphinx would have given
# for free, the docstrings' Sphinx cross-reference roles, is handled by one griffe extension
# (docs/hooks/sphinx_roles.py) that turns them into autorefs; in strict mode a role naming
# something that does not exist fails the build, as do broken links between pages.

site_name: hri-safety-gym
site_description: >-
  A Gymnasium/MuJoCo benchmark for human safety in close-proximity human-robot interaction
  (AVM, GVM-SI, Withdrawal).
docs_dir: docs
site_dir: site
strict: true

exclude_docs: |
  hooks/

not_in_nav: |
  results/scripted/report.md
  results/stochastic/report.md

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: google
            docstring_options:
              # "Args:" lines that document two parameters at once ("d_min, d_max: ...") are
              # kept as written; missing annotations are not errors.
              warn_unknown_params: false
              warn_missing_types: false
            extensions:
              - docs/hooks/sphinx_roles.py:SphinxRoles
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            filters: ["!^_"]
            show_if_no_docstring: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - concepts/index.md
      - The safety state: concepts/safety-state.md
      - A safety filter: concepts/filters.md
      - The info contract: concepts/info.md
      - Who caused a contact: concepts/attribution.md
      - The verdicts: concepts/verdicts.md
  - Tutorials:
      - Evaluate the methods: tutorials/evaluate.md
      - Train with a filter: tutorials/train.md
      - Falsify a method: tutorials/falsify.md
      - Use it in CI: tutorials/ci.md
      - Bring your own filter, controller or policy: tutorials/bring_your_own.md
  - Reference:
      - Environments: environments.md
      - Evaluation: evaluation.md
      - Results: results.md
      - The method library: safety.md
      - Layouts: layouts.md
      - Layout search: layout_search.md
      - Human motion: human_motion.md
      - Falsification: falsification.md
      - Reinforcement learning: rl.md
      - Performance: performance.md
      - Vector envs: vector.md
  - API:
      - api/index.md
      - hri_safety_gym: api/package.md
      - envs: api/envs.md
      - safety: api/safety.md
      - wrappers: api/wrappers.md
      - methods: api/methods.md
      - baselines: api/baselines.md
      - evaluation: api/evaluation.md
      - metrics: api/metrics.md
      - rl: api/rl.md
      - vector: api/vector.md
      - errors: api/errors.md
      - jit: api/jit.md
      - cli: api/cli.md
  - Changelog: changelog.md
