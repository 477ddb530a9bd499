# The documentation site: `make docs` (mkdocs build --strict) writes it to site/. It works offline,
# opened from the file system (site/index.html) or served: it asks no other host for anything.
# A new page: put it in docs/ and add one line under nav (chapters are in reading order).
site_name: swarmscout
site_description: Fast, faithful simulation of drone networks that search an area for a target and report it over multi-hop radio links
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false  # the built site opens from the file system (site/index.html)

theme:
  name: material
  font: false  # the system's fonts: no web fonts fetched from another host
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight

plugins:
  - search
  # search from file:// too (the index as a script, the search worker in an iframe), and
  # use_directory_urls off, so that every link opens from the file system
  - offline
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            extensions:
              - scripts/griffe_doctests.py:DoctestFences
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: true
            merge_init_into_class: true

# the build fails on a public object of the API pages without a docstring, on a reST role left in a
# docstring (cross-references are mkdocstrings' [`name`][swarmscout.path]), and on a chapter of the
# nav that the home page does not list
hooks:
  - scripts/docs_hooks.py

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

not_in_nav: |
  /dev/*

nav:
  - Home: index.md
  - Chapters:
      - Installing, and the wheel: install.md
      - The model: model.md
      - Scenario fields: fields.md
      - Architecture: architecture.md
      - Planners: planners.md
      - Realism: realism.md
      - The network, ideal or protocol: network.md
      - Reproduction of the paper: reproduction.md
      - The hybrid study: hybrid.md
      - Performance: performance.md
      - Scaling sweeps: scaling.md
      - Limits, Ctrl-C and verified results: limits.md
      - Reinforcement learning: rl.md
      - ns-3 co-simulation: ns3.md
      - Visualisation: visualisation.md
  - API reference:
      - The package: api/index.md
      - Scenarios: api/scenario.md
      - Simulation and metrics: api/simulation.md
      - Missions and recordings: api/mission.md
      - Learning environments: api/env.md
      - Network simulators: api/ns3.md
      - Planners: api/planners.md
      - Sweeps and backends: api/sweeps.md
      - Visualisation: api/viz.md
      - Errors and files: api/errors.md
  - For contributors:
      - Internal contracts: dev/contracts.md

extra:
  # the offline plugin's Web Worker shim for file:// pages, vendored (npm's iframe-worker) rather
  # than loaded from a CDN
  polyfills:
    - assets/vendor/iframe-worker/shim.js
