//! The entry point for build scripts: model file in, generated Rust written to `OUT_DIR`.

use std::io;
use std::path::{Path, PathBuf};

use fcm_dynamics::{derive_model, DeriveOptions};
use fcm_model::{load_model_with, Chain, Model, ModelError, ModelWarning};

use crate::generate::{generate, GeneratedCode, ModuleInfo};

/// What can go wrong when compiling a model.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The model file is malformed or physically impossible.
    #[error("{0}")]
    Model(Box<ModelError>),
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
    /// No model file was given ([`Config::model`]).
    #[error("no model file: call `Config::model` with the path of the robot's model file")]
    NoModel,
    /// No output directory was given and `OUT_DIR` is not set.
    #[error("no output directory: call `out_dir` or run from a build script (OUT_DIR)")]
    NoOutDir,
}

impl From<ModelError> for Error {
    fn from(e: ModelError) -> Error {
        Error::Model(Box::new(e))
    }
}

/// The result of [`Config::compile`].
#[derive(Clone, Debug)]
pub struct Compiled {
    /// The file written (or left as it was).
    pub path: PathBuf,
    /// `false` if the file already had these contents and was not touched.
    pub changed: bool,
    /// The generated code and its operation counts.
    pub code: GeneratedCode,
    /// The model's warnings.
    pub warnings: Vec<ModelWarning>,
}

/// Compiles a model file into Rust, prost-build style.
///
/// ```no_run
/// // build.rs
/// fn main() {
///     // prints cargo:rerun-if-changed for the model file itself, and its warnings
///     if let Err(e) = fcm_codegen::Config::new().model("models/arm.toml").module("arm").compile() {
///         eprint!("{}", fcm_codegen::render_compile_error(&e));
///         std::process::exit(1);
///     }
/// }
/// // lib.rs: pub mod arm { fcm_runtime::include_model!("arm"); }
/// ```
#[derive(Clone, Debug)]
pub struct Config {
    model: Option<PathBuf>,
    out_dir: Option<PathBuf>,
    file_name: String,
    options: DeriveOptions,
    cargo_warnings: bool,
    load: fcm_model::LoadOptions,
}

impl Default for Config {
    fn default() -> Config {
        Config::new()
    }
}

impl Config {
    /// No model yet ([`Config::model`] is required), output `$OUT_DIR/fcm_model.rs`.
    pub fn new() -> Config {
        Config {
            model: None,
            out_dir: None,
            file_name: "fcm_model.rs".to_string(),
            options: DeriveOptions::default(),
            cargo_warnings: true,
            load: fcm_model::LoadOptions::default(),
        }
    }

    /// URDF models: the link at the end of the serial chain to read from a tree (a URDF
    /// that is a single chain is read whole without it). Ignored for fcm model files.
    pub fn tip(mut self, link: &str) -> Config {
        self.load.tip = Some(link.to_string());
        self
    }

    /// URDF models: the link the chain starts from (default: the root).
    pub fn base(mut self, link: &str) -> Config {
        self.load.base = Some(link.to_string());
        self
    }

    /// The derivation's formulation (default [`fcm_dynamics::Method::Auto`]).
    pub fn method(mut self, method: fcm_dynamics::Method) -> Config {
        self.options.method = method;
        self
    }

    /// The model file (required): an fcm model file (TOML) or a URDF file (`.urdf`, see
    /// [`Config::tip`]). A relative path is relative to the working directory:
    /// in a build script, the package's root.
    pub fn model(mut self, path: impl AsRef<Path>) -> Config {
        self.model = Some(path.as_ref().to_path_buf());
        self
    }

    /// Where to write (default: `OUT_DIR`).
    pub fn out_dir(mut self, dir: impl AsRef<Path>) -> Config {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// The output file's name (default `fcm_model.rs`).
    pub fn file_name(mut self, name: &str) -> Config {
        self.file_name = name.to_string();
        self
    }

    /// Whether [`Config::compile`] in a build script shows the model's warnings as cargo
    /// warnings (default `true`).
    pub fn cargo_warnings(mut self, show: bool) -> Config {
        self.cargo_warnings = show;
        self
    }

    /// Names the generated module: the file becomes `<name>.rs`, which
    /// `fcm_runtime::include_model!("<name>")` includes.
    pub fn module(self, name: &str) -> Config {
        self.file_name(&format!("{name}.rs"))
    }

    /// Loads, derives and emits, in memory.
    pub fn generate(&self) -> Result<(Model, GeneratedCode), Error> {
        let path = self.model.as_ref().ok_or(Error::NoModel)?;
        let model = load_model_with(path, &self.load)?;
        let label = path
            .file_name()
            .map_or_else(|| "model".to_string(), |n| n.to_string_lossy().into_owned());
        let code = generate_model_with(&model, &label, &self.options)?;
        Ok((model, code))
    }

    /// Generates and writes the file, only if its contents changed (so cargo does not
    /// rebuild needlessly). Nothing is written when the model is rejected.
    ///
    /// In a build script (no [`Config::out_dir`], so the output goes to `OUT_DIR`) it also
    /// tells cargo to rerun when the model file changes, and shows the model's warnings as
    /// cargo warnings.
    pub fn compile(&self) -> Result<Compiled, Error> {
        let in_build_script = self.out_dir.is_none();
        let dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => std::env::var_os("OUT_DIR")
                .map(PathBuf::from)
                .ok_or(Error::NoOutDir)?,
        };
        if in_build_script {
            if let Some(model) = &self.model {
                println!("cargo:rerun-if-changed={}", model.display());
            }
        }
        let (model, code) = self.generate()?;
        if in_build_script && self.cargo_warnings {
            for w in &model.warnings {
                for line in fcm_model::render_warning(w).lines() {
                    println!("cargo:warning={line}");
                }
            }
        }
        let path = dir.join(&self.file_name);
        let changed = write_if_changed(&path, code.code.as_bytes())?;
        Ok(Compiled {
            path,
            changed,
            code,
            warnings: model.warnings,
        })
    }
}

/// The module facts of a chain.
pub fn module_info(model: &Model, source: &str) -> ModuleInfo {
    let chain: &Chain = &model.chain;
    ModuleInfo {
        source: source.to_string(),
        model_name: chain.name.clone(),
        joint_names: chain.joints.iter().map(|j| j.name.clone()).collect(),
        joint_limits: chain.joints.iter().map(|j| j.limits).collect(),
        kinds: chain.joints.iter().map(|j| j.kind).collect(),
    }
}

/// Derives and emits a loaded model; `source` names it in the header.
pub fn generate_model(model: &Model, source: &str) -> Result<GeneratedCode, Error> {
    generate_model_with(model, source, &DeriveOptions::default())
}

/// [`generate_model`] with explicit derivation options.
pub fn generate_model_with(
    model: &Model,
    source: &str,
    options: &DeriveOptions,
) -> Result<GeneratedCode, Error> {
    let d = derive_model(model, options).map_err(Error::Model)?;
    Ok(generate(&d, &module_info(model, source)))
}

/// Writes `contents` to `path` unless it already holds exactly that, atomically
/// ([`fcm_model::files::write_if_changed`]). Returns whether the file changed.
pub fn write_if_changed(path: &Path, contents: &[u8]) -> Result<bool, Error> {
    fcm_model::files::write_if_changed(path, contents).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Renders any error of [`Config::compile`]: a model error located, as
/// [`fcm_model::render_error`] does, other errors as one `error: ...` line.
pub fn render_compile_error(e: &Error) -> String {
    match e {
        Error::Model(m) => fcm_model::render_error(m),
        other => format!(
            "error: {}\n",
            fcm_model::diagnostic::visible(
                &other.to_string(),
                fcm_model::diagnostic::MAX_MESSAGE_LEN
            )
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_config_without_a_model_is_an_error_and_writes_nothing() {
        let dir = std::env::temp_dir().join(format!("fcm-no-model-{}", std::process::id()));
        let e = Config::new().out_dir(&dir).compile().unwrap_err();
        assert!(matches!(e, Error::NoModel), "{e}");
        assert!(e.to_string().contains("Config::model"), "{e}");
        assert!(!dir.join("fcm_model.rs").exists());
    }
}
