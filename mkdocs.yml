site_name: swingspring-mj
site_description: The resonant swinging spring of Holm & Lynch as a MuJoCo model, with reference engines, theory and an analysis harness
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting_started.md
  - The paper, reproduced: paper.md
  - The report: report.md
  - Engines and theory: engines.md
  - Second-order theory: second_order.md
  - Monodromy: monodromy.md
  - "Monodromy: the lab experiment": monodromy_lab.md
  - The model: model.md
  - "Model files (--model)": model_files.md
  - The real spring and tune: real_spring.md
  - Measuring a filmed spring: measuring_a_real_spring.md
  - Film your spring: film_your_spring.md
  - Identifying a spring (fit): fit.md
  - Sweeps and studies: sweeps.md
  - Sweep files: sweep_files.md
  - Movies: movies.md
  - Failure behaviour: failure.md
  - Performance: performance.md
  - Architecture: architecture.md
  - API reference:
      - swingspring_mj: api/index.md
      - swingspring_mj.theory: api/theory.md
      - swingspring_mj.measure: api/measure.md
  - Changelog: changelog.md
hooks:
  - docs/_hooks/api_reference.py
exclude_docs: |
  _hooks/
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: numpy
            extensions:
              - docs/_hooks/griffe_split_params.py:SplitParameterGroups
            show_root_heading: true
            show_root_full_path: false
            show_source: false
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true
validation:
  omitted_files: warn
  not_found: warn
  unrecognized_links: warn
  anchors: warn
