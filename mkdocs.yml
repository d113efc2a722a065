site_name: shoreviz
site_description: Correct a drone camera's yaw, pitch and roll (and a ship's heading) by matching a nautical chart to the photo's edges, with every step inspectable in Rerun.
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences

# a broken link, a missing anchor or a nav entry without its page is a warning, and --strict
# (CI: `mkdocs build --strict`) turns every warning into a failure
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started:
      - Set up and tests: setup.md
      - Examples: examples.md
      - Real photos: real-photos.md
  - Commands:
      - correct: commands/correct.md
      - batch: commands/batch.md
      - reference: commands/reference.md
      - evaluate: commands/evaluate.md
      - check-shape: commands/check-shape.md
      - view: commands/view.md
      - simulate: commands/simulate.md
      - demo: commands/demo.md
      - panorama: commands/panorama.md
      - simulate-panorama: commands/simulate-panorama.md
      - locate: commands/locate.md
      - positions: commands/positions.md
      - cache: commands/cache.md
      - export: commands/export.md
      - ortho: commands/ortho.md
  - Reference:
      - JSON contracts: contracts.md
      - Conventions: conventions.md
      - Camera files: formats/camera.md
      - Pose files: formats/poses.md
      - Exports: formats/exports.md
      - What a recording shows: recording.md
      - Layout of the code: layout.md
  - Background:
      - The method: background/method.md
      - Trust: background/trust.md
      - Harbours: background/harbours.md
      - The ship: background/ship.md
      - Projection centres: background/positions.md
      - Design notes: background/design-notes.md
      - Mapping: mapping.md
  - Operations:
      - Performance: performance.md
      - Long runs: long-runs.md
  - Measurements: measurements.md
