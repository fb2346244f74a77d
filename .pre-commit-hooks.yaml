# The hooks this repository gives pre-commit (https://pre-commit.com); how to
# use them from a project's .pre-commit-config.yaml: docs/reference/cli.md.
#
# projrender-validate runs `projrender validate` on the configs a commit
# changes: every frame and every mesh file checked, nothing rendered; exit
# status 2 and one `error:` line per problem, naming the file, if any is bad.
# By default the configs are the YAML files in a folder named configs/ (other
# YAML, a CI workflow say, is not a projrender config); a project whose
# configs live elsewhere sets `files:` in its own .pre-commit-config.yaml.
- id: projrender-validate
  name: projrender validate
  description: Check projrender configs (every frame, every mesh file) without rendering.
  entry: projrender validate
  language: python
  types: [yaml]
  files: (^|/)configs/
