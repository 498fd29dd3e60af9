# The documentation site: `make docs` builds it into site/, `make lint` builds it with
# --strict (a broken link, a page missing from the nav or a docstring warning fails).
# The pages are docs/*.md, which also read as plain Markdown where the repository is browsed;
# the API reference (docs/api/) is rendered from the docstrings and python/idiorust/_core.pyi.
site_name: idiorust
site_description: Idiotypic immune-network behaviour arbitration for simulated mobile robots
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

# Every link of a page is checked, and the anchors too: a link to a page or a heading that
# does not exist fails the build. Pages link files outside docs/ (the crates, the tests) as
# code spans, not links, so that every link resolves both in the site and in the repository.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [python]
          options:
            # Static analysis only: the native module is read from its stub, _core.pyi, so
            # the site needs no build of it (and shows the stub's docs, not the runtime's).
            allow_inspection: false
            # Every public name, the stub's undocumented ones with their signatures.
            show_if_no_docstring: true
            # The docstrings' reST roles and literal-block markers, read as Markdown.
            extensions:
              - scripts/griffe_rest.py:RestInline
            # The docstrings are prose (with reST roles), no Google or NumPy sections.
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true

nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Installing and citing: install.md
  - The model:
      - model.md
      - sim.md
      - stage.md
  - Experiments:
      - experiments.md
      - sweeps.md
      - statistics.md
      - robustness.md
      - study.md
      - fit.md
      - analysis.md
      - optimum.md
      - replay.md
      - mcap.md
  - Extending:
      - controllers.md
      - gym.md
      - embedding.md
      - layout.md
  - API reference:
      - api/index.md
      - api/stats.md
      - api/plan.md
      - api/engines.md
      - api/runs.md
      - api/viz.md
      - api/report.md
      - api/study.md
      - api/gym.md
      - api/modules.md
