# Jupyter Book 1 configuration for the Robotics I (21 November 2014) course site.
# The source directory is the repository root: only the files in _toc.yml are built.
title: "Robotics I — classroom test of 21 November 2014"
author: "Robotics I course material"
copyright: "2014–2025"
logo: ""
only_build_toc_files: true
exclude_patterns:
  - _build
  - .venv
  - .git
  - .ci
  - .pytest_cache
  - .ruff_cache
  - "**.ipynb_checkpoints"
  - "*.egg-info"
  - course
  - "course*"
  - exercises
  - autograder
  - solutions
  - book/tests
  - book/_tools
  - book/_ext
  - README.md

execute:
  execute_notebooks: cache     # jupyter-cache under _build/.jupyter_cache: unchanged chapters are free
  timeout: 120                 # seconds per cell
  allow_errors: false
  stderr_output: warn          # a library warning printed in a chapter is a bug (-W fails on it)

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - substitution

html:
  favicon: book/_static/favicon.svg  # else browsers request /favicon.ico (a 404)
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  extra_footer: ""
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

repository:
  url: ""
  path_to_book: ""
  branch: main

latex:
  latex_engine: pdflatex

sphinx:
  local_extensions:
    book_assets: book/_ext
    mathml: book/_ext
    icons: book/_ext
    images: book/_ext
  config:
    # Jupyter Book's default list minus sphinx_thebe (no live code, no CDN) and intersphinx;
    # sphinx_comments stays (Jupyter Book always sets its config) but is off (html.comments).
    extensions:
      - sphinx_togglebutton
      - sphinx_copybutton
      - myst_nb
      - jupyter_book
      - sphinx_comments
      - sphinx_external_toc
      - sphinx_design
      - sphinx_book_theme
      - book_assets
      - mathml
      - icons
      - images
    html_static_path: [book/_static]
    html_math_renderer: mathml       # book/_ext/mathml.py: MathML at build time, no MathJax
    html_copy_source: false           # hidden cells would leak in _sources
    html_show_sourcelink: false
    html_context:
      default_mode: light              # else pydata-sphinx-theme logs "Got invalid theme mode"
    html_theme_options:             # replaces Jupyter Book's: no buttons that need _sources or a repo
      search_bar_text: "Search this book..."
      home_page_in_toc: true
      use_download_button: false
      use_fullscreen_button: false
      use_repository_button: false
      use_issues_button: false
      use_edit_page_button: false
      use_source_button: false
      launch_buttons: {}
      repository_url: ""
    nb_execution_raise_on_error: true # a cell error stops the build (and -W fails it)
    nb_merge_streams: true
    book_watch_packages: [solutions, book/practice]  # re-execute when they change
