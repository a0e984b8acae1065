//! `flexarm serve`: the operator's page and its API on loopback
//! (`flexarm_web`), the run history under `--data`. Ctrl-C ends it.

use anyhow::Context;
use std::net::SocketAddr;
use std::path::PathBuf;

#[derive(clap::Args)]
pub struct Args {
    /// Address to listen on; port 0 takes a free one (the bound address is printed).
    #[arg(long, default_value = "127.0.0.1:8080")]
    listen: SocketAddr,
    /// The data folder: the run history (flexarm.sqlite) lives here.
    #[arg(long, default_value = "flexarm-data")]
    data: PathBuf,
    /// Accept a --listen address that is not loopback: anyone who reaches it can run the arm.
    #[arg(long)]
    allow_remote: bool,
    /// A remote plant (`flexarm plant`'s address) the page may run on; repeat for more.
    #[arg(long = "plant")]
    plants: Vec<SocketAddr>,
}

pub fn run(args: &Args) -> anyhow::Result<()> {
    if !args.listen.ip().is_loopback() {
        anyhow::ensure!(
            args.allow_remote,
            "--listen {}: not a loopback address; the server has no authentication, so pass --allow-remote to let other computers use it",
            args.listen
        );
        eprintln!(
            "warning: listening on {}, not loopback: anyone who can reach it can run the arm",
            args.listen
        );
    }
    if let Some(meta) = std::fs::metadata(&args.data).ok().filter(|m| !m.is_dir()) {
        anyhow::bail!(
            "--data {}: a {}, not a folder",
            args.data.display(),
            if meta.is_file() { "file" } else { "special file" }
        );
    }
    std::fs::create_dir_all(&args.data).with_context(|| format!("creating {}", args.data.display()))?;
    // The history opens (or is refused) before the server says it serves.
    let store = flexarm_web::store::RunStore::open(&args.data)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("starting the server's runtime")?;
    runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(args.listen)
            .await
            .with_context(|| format!("listening on {}", args.listen))?;
        outln!(
            "serving http://{} (history in {})",
            listener.local_addr()?,
            args.data.display()
        );
        let shutdown = async {
            let _ = tokio::signal::ctrl_c().await;
        };
        let lab = flexarm_web::lab::Lab::thesis().with_remote_plants(args.plants.clone());
        flexarm_web::api::serve(listener, store, lab, shutdown).await?;
        anyhow::Ok(())
    })
}
