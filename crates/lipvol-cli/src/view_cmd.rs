//! `lipvol view`: the browser viewer (crates/lipvol-view) for one volume, served until
//! Ctrl-C. The page's URL, with its access token, is the first line of stdout.

use std::io::Write;
use std::sync::Arc;

use clap::Args;
use lipvol_view::access::is_loopback;
use lipvol_view::{FrameBudget, Viewer, ViewerConfig};

use crate::error::CliError;
use crate::input::VolumeArgs;

#[derive(Args, Debug)]
pub struct ViewArgs {
    #[command(flatten)]
    pub input: VolumeArgs,
    #[command(flatten)]
    #[allow(dead_code)] // read by scene::expand before clap parses
    pub scene: crate::scene::SceneArgs,
    /// Port to listen on (default: any free port).
    #[arg(long, default_value_t = 0)]
    pub port: u16,
    /// Address to listen on. Anything but loopback lets other machines reach the volume
    /// (they still need the token).
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Open the page in the system's browser.
    #[arg(long)]
    pub open: bool,
}

pub fn run(a: ViewArgs) -> Result<(), CliError> {
    let loaded = a.input.load()?;
    let g = loaded.volume().grid();
    eprintln!(
        "lipvol view: {} ({} x {} x {} {}): building the hierarchy...",
        loaded.name,
        g.dims[0],
        g.dims[1],
        g.dims[2],
        loaded.volume().dtype().name()
    );
    let (mut scene, seconds) = loaded.scene()?;
    // The page's frames are rarely above 1024^2: the leap maps get what such a frame leaves.
    // Every frame and screenshot is checked again before it renders.
    loaded.budget_render(&mut scene, (1024, 1024))?;
    eprintln!("lipvol view: hierarchy built in {:.0} ms", 1e3 * seconds);
    if !is_loopback(&a.host) {
        eprintln!(
            "lipvol view: warning: listening on {}, not loopback: anyone who can reach this \
             address and learns the URL can see the volume",
            a.host
        );
    }
    let config = ViewerConfig {
        host: a.host.clone(),
        port: a.port,
        name: loaded.name.clone(),
        budget: loaded.budget().map(|budget| FrameBudget {
            budget,
            option: "--max-memory",
        }),
    };
    let viewer = Viewer::start(Arc::new(scene), &config).map_err(CliError::failure)?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{}", viewer.url())
        .and_then(|_| out.flush())
        .map_err(|e| CliError::failure(format!("cannot write the URL: {e}")))?;
    drop(out);
    eprintln!("lipvol view: serving; Ctrl-C stops");
    if a.open
        && let Err(e) = open::that_detached(viewer.url())
    {
        eprintln!("lipvol view: cannot start a browser ({e}); open the URL above");
    }
    viewer.wait();
    Ok(())
}
