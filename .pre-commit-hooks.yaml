# tcmpc's hook for pre-commit (https://pre-commit.com): lint the task files of a repository on every commit.
# `tcmpc lint` reports every YAML file without a top-level `tcmpc:` key as TC003, so the files the hook sees are
# narrowed in the consuming repository's .pre-commit-config.yaml with `files:` (e.g. `files: ^tasks/`); by
# default it sees every YAML file outside dot-folders (.github/ and the like) and dotfiles. See docs/integration.md.
- id: tcmpc-lint
  name: tcmpc lint
  description: Check tcmpc task files (schema, geometry, transitions, reachability) without planning.
  entry: tcmpc lint
  language: python
  types: [yaml]
  exclude: (^|/)\.
  require_serial: false
