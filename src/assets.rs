//! Assets compiled into the binary, so a release build runs from any directory.
//! The files live under `assets/` at the repository root.

/// One embedded text asset.
pub struct EmbeddedAsset {
    /// Path relative to `assets/`, e.g. `scenes/dam_break.toml`.
    pub path: &'static str,
    pub text: &'static str,
}

/// One embedded binary asset (an image).
pub struct EmbeddedBinary {
    /// Path relative to `assets/`, e.g. `masks/sphlux_logo.png`.
    pub path: &'static str,
    pub bytes: &'static [u8],
}

macro_rules! embed {
    ($($p:literal),* $(,)?) => {
        &[$(EmbeddedAsset { path: $p, text: include_str!(concat!("../assets/", $p)) }),*]
    };
}

/// Built-in scenes, listed by `sphlux --list-scenes`. The first one is the default.
pub const SCENES: &[EmbeddedAsset] = embed!(
    "scenes/dam_break.toml",
    "scenes/double_dam_break.toml",
    "scenes/dye_drop.toml",
    "scenes/drop_on_plate.toml",
    "scenes/checker_tank.toml",
    "scenes/radial_concentration.toml",
    "scenes/blocks_into_basin.toml",
    "scenes/checker_board.toml",
    "scenes/mixer.toml",
    "scenes/orbiting_fluids.toml",
    "scenes/feather_drop.toml",
    "scenes/feather_gradient.toml",
    "scenes/feather_solvent_drop.toml",
    "scenes/t_sensor.toml",
    "scenes/feather_checker.toml",
    "scenes/warm_plume.toml",
    "scenes/moist_inlet.toml",
    "scenes/evaporating_drop.toml",
    "scenes/steamed_mirror.toml",
    "scenes/mirror_condensation.toml",
    "scenes/cold_glass.toml",
    "scenes/tiny.toml",
);

/// Example camera paths, referable from scenes by their path (e.g. `camera_paths/flyby.toml`).
pub const CAMERA_PATHS: &[EmbeddedAsset] =
    embed!("camera_paths/flyby.toml", "camera_paths/orbit_tank.toml",);

/// Colour maps / transfer functions, referable by name (`viridis`) from `render.colormap`.
pub const TRANSFER_FUNCTIONS: &[EmbeddedAsset] = embed!(
    "transfer_functions/viridis.toml",
    "transfer_functions/inferno.toml",
    "transfer_functions/coolwarm.toml",
    "transfer_functions/grayscale.toml",
    "transfer_functions/bands.toml",
);

/// Film masks (greyscale PNGs, `boundaries.N.texture.mask`): a scene's mask path that names no
/// file on disk falls back to the one of the same path here (`masks/sphlux_logo.png`), so the
/// built-in scenes run from any directory. `scripts/make_mask.py` writes them.
pub const MASKS: &[EmbeddedBinary] = &[EmbeddedBinary {
    path: "masks/sphlux_logo.png",
    bytes: include_bytes!("../assets/masks/sphlux_logo.png"),
}];

/// The embedded binary of `list` at `path` relative to `assets/` (an `assets/` prefix is
/// allowed, as is a `./`).
pub fn find_binary<'a>(list: &'a [EmbeddedBinary], path: &str) -> Option<&'a EmbeddedBinary> {
    let path = path.strip_prefix("./").unwrap_or(path);
    let path = path.strip_prefix("assets/").unwrap_or(path);
    list.iter().find(|a| a.path == path)
}

/// Name of the default scene (`cargo run --release` renders it).
pub const DEFAULT_SCENE: &str = "dam_break";

/// File stem of an asset path: `scenes/dam_break.toml` → `dam_break`.
pub fn stem(path: &str) -> &str {
    let file = path.rsplit('/').next().unwrap_or(path);
    file.strip_suffix(".toml").unwrap_or(file)
}

/// Finds an embedded asset by stem or by path relative to `assets/`.
pub fn find<'a>(list: &'a [EmbeddedAsset], name: &str) -> Option<&'a EmbeddedAsset> {
    let name = name.strip_prefix("assets/").unwrap_or(name);
    list.iter().find(|a| a.path == name || stem(a.path) == name)
}
