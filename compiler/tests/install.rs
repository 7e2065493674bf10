//! mpcgen as a user installs and drives it from a shell: `--version`, `--help`, completion
//! scripts, and `cargo install --path compiler` into a temporary root.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("compiler/ has a parent")
        .to_path_buf()
}

fn mpcgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mpcgen"))
        .args(args)
        .output()
        .expect("the mpcgen binary runs")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

const SUBCOMMANDS: [&str; 4] = ["check", "generate", "schema", "completions"];

#[test]
fn version_names_the_package_version() {
    let o = mpcgen(&["--version"]);
    assert!(o.status.success());
    assert_eq!(
        stdout(&o),
        format!("mpcgen {}\n", env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn help_describes_every_subcommand_and_option() {
    let top = stdout(&mpcgen(&["--help"]));
    for sub in SUBCOMMANDS {
        let line = top.lines().find(|l| l.trim_start().starts_with(sub));
        let described = line.is_some_and(|l| l.split_whitespace().count() > 2);
        assert!(
            described,
            "`mpcgen --help` does not describe `{sub}`:\n{top}"
        );
        let o = mpcgen(&[sub, "-h"]);
        assert!(o.status.success(), "{sub} -h");
        let help = stdout(&o);
        // Every argument and option line of clap's help carries a description after the name.
        for l in help.lines().filter(|l| l.starts_with("  ")) {
            assert!(
                l.trim().contains("  "),
                "`mpcgen {sub} -h`: undescribed `{l}`"
            );
        }
    }
    assert!(top.contains("Exit codes") && top.contains("docs/spec-format.md"));
}

/// What bash completes for the words `line` (the last word is the one being completed).
fn bash_completions(script: &str, line: &[&str]) -> Vec<String> {
    let words = line
        .iter()
        .map(|w| format!("'{w}'"))
        .collect::<Vec<_>>()
        .join(" ");
    let prog = format!(
        "{script}\nCOMP_WORDS=({words}); COMP_CWORD={}; COMP_LINE='{}'; COMP_POINT=${{#COMP_LINE}}\n\
         _mpcgen mpcgen '{}' '{}'\nprintf '%s\\n' \"${{COMPREPLY[@]}}\"",
        line.len() - 1,
        line.join(" "),
        line[line.len() - 1],
        line[line.len() - 2],
    );
    let o = Command::new("bash")
        .arg("-c")
        .arg(prog)
        .output()
        .expect("bash runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    stdout(&o).lines().map(str::to_string).collect()
}

#[test]
fn bash_completes_subcommands_options_and_values() {
    if Command::new("bash").arg("--version").output().is_err() {
        eprintln!("no bash on this machine: skipped");
        return;
    }
    let script = stdout(&mpcgen(&["completions", "bash"]));
    let subs = bash_completions(&script, &["mpcgen", ""]);
    for sub in SUBCOMMANDS {
        assert!(subs.iter().any(|s| s == sub), "{sub} not in {subs:?}");
    }
    let opts = bash_completions(&script, &["mpcgen", "generate", "--"]);
    for opt in ["--out-dir", "--message-format", "--help"] {
        assert!(opts.iter().any(|s| s == opt), "{opt} not in {opts:?}");
    }
    let values = bash_completions(&script, &["mpcgen", "check", "--message-format", ""]);
    assert_eq!(values, ["human", "json"]);
}

#[test]
fn zsh_and_fish_scripts_name_every_subcommand() {
    for shell in ["zsh", "fish"] {
        let o = mpcgen(&["completions", shell]);
        assert!(o.status.success());
        let script = stdout(&o);
        for sub in SUBCOMMANDS {
            assert!(script.contains(sub), "{shell} script lacks {sub}");
        }
    }
    assert_eq!(mpcgen(&["completions", "tcsh"]).status.code(), Some(2));
}

/// `cargo install --path compiler` into a temporary root, then the installed binary checks a
/// spec. Ignored by default: it builds mpcgen once more in its own target folder (kept in
/// `CARGO_TARGET_TMPDIR`, so later runs are incremental). Run with
/// `cargo test -p mpcgen --test install -- --ignored`.
#[test]
#[ignore = "builds mpcgen again (about two minutes cold); run with --ignored"]
fn cargo_install_puts_a_working_mpcgen_in_a_temporary_root() {
    let tmp = Path::new(env!("CARGO_TARGET_TMPDIR"));
    let dest = tmp.join(format!("install-root-{}", std::process::id()));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let o = Command::new(cargo)
        .args(["install", "--locked", "--offline", "--debug", "--path"])
        .arg(root().join("compiler"))
        .arg("--root")
        .arg(&dest)
        .arg("--target-dir")
        .arg(tmp.join("install-target"))
        .output()
        .expect("cargo runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bin = dest
        .join("bin")
        .join(format!("mpcgen{}", std::env::consts::EXE_SUFFIX));
    let v = Command::new(&bin).arg("--version").output().unwrap();
    assert_eq!(
        stdout(&v),
        format!("mpcgen {}\n", env!("CARGO_PKG_VERSION"))
    );
    let spec = root().join("specs/double_integrator.yaml");
    let c = Command::new(&bin).arg("check").arg(spec).output().unwrap();
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    let _ = std::fs::remove_dir_all(&dest);
}
