# Table of contents: the intro, then one chapter per exam exercise.
format: jb-book
root: book/intro
chapters:
  - file: book/chapters/01_transmission
  - file: book/chapters/02_puma_dh
  - file: book/chapters/03_workspace_3r
  - file: book/chapters/04_cartesian_ik
