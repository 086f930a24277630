"""Loading of experiment configs: the shared YAML loading of `fcctl.schema.loader`, re-exported
for the importers of `fcctl.config.loader`, and the experiment loaded when none is named."""

from fcctl.schema.loader import (
    CROSS_SECTION_ERROR,
    ModelT,
    PathKey,
    YamlDocument,
    apply_overrides,
    dump_yaml,
    files_read_once,
    parse_yaml,
    read_once,
    read_yaml,
    resolve_file,
    shipped_configs,
    validate,
)

#: The experiment of `fcctl run` / `fcctl validate` without a file, under `shipped_configs()`.
DEFAULT_EXPERIMENT = "paper/point_surface.yaml"

__all__ = [
    "CROSS_SECTION_ERROR",
    "DEFAULT_EXPERIMENT",
    "ModelT",
    "PathKey",
    "YamlDocument",
    "apply_overrides",
    "dump_yaml",
    "files_read_once",
    "parse_yaml",
    "read_once",
    "read_yaml",
    "resolve_file",
    "shipped_configs",
    "validate",
]
