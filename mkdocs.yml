site_name: templan
site_description: Learn hierarchical task models from demonstrations; check, execute and enumerate plans.
repo_url: https://example.invalid/templan
strict: true
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Quickstart: quickstart.md
  - Shipped examples: examples.md
  - Concepts: concepts.md
  - Tutorial: tutorial.md
  - Command line: cli.md
  - Domain files: domains.md
  - Choosing the best plan: best.md
  - Teaching sets: teaching.md
  - Active teaching: active.md
  - Robust learning: robust.md
  - Drawing and explaining: drawing.md
  - Embedding in planners and toolkits: embedding.md
  - The teaching studio: studio.md
  - Performance: performance.md
  - The Chapter 5 experiment: experiment.md
  - Scaling out: scaling.md
  - Implementation: implementation.md
  - API reference:
      - Models (TEM, Node): reference/model.md
      - Learning: reference/learn.md
      - Notation: reference/notation.md
      - Checking plans: reference/check.md
      - Execution: reference/execute.md
      - Counting and enumerating: reference/orders.md
      - Teaching sets: reference/teach.md
      - Active teaching: reference/active.md
      - Robust learning: reference/robust.md
      - Saving and loading: reference/serialize.md
      - Reading demos and models: reference/readers.md
      - Summaries (map-reduce): reference/summary.md
      - Scaling out (Dask, log reports): reference/scale.md
      - Domains: reference/domain.md
      - Constraint source: reference/constraints.md
      - Planners and toolkits: reference/interop.md
      - Drawing: reference/draw.md
      - Explaining and diffs: reference/explain.md
      - The Chapter 5 experiment: reference/experiment.md
      - The teaching studio: reference/studio.md
      - Shipped examples: reference/examples.md
      - Errors: reference/errors.md
  - Changelog: changelog.md
