//! The operator page in a real headless Chromium (issue 15 §4), driven over
//! the DevTools protocol with mouse clicks: it builds a motion from
//! primitives and previews it, runs it live and sees the live plot update
//! with every sample, opens the run from the history, runs a second,
//! overlays the two, stops a third with the E-stop, runs the comparison
//! and a modal test from their sections and shows their pages. It prints what it
//! measured (the page's load time, the live plot's frames per second) and,
//! where FLEXARM_SCREENSHOTS names a folder, leaves screenshots there.
//! `.ci/run` installs Debian's chromium and sets FLEXARM_REQUIRE_BROWSER=1,
//! so there a missing browser fails the test; elsewhere it is skipped.

mod devtools;
use devtools::Browser;
use std::time::Duration;

const MINUTE: Duration = Duration::from_secs(60);

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("flexarm-web-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

async fn screenshot(browser: &mut Browser, name: &str) {
    if let Some(dir) = std::env::var_os("FLEXARM_SCREENSHOTS") {
        let png = browser.screenshot().await;
        std::fs::write(std::path::Path::new(&dir).join(name), png).unwrap();
    }
}

/// The newest run's id in the history table, once it lists one.
async fn newest_run(browser: &mut Browser) -> i64 {
    browser
        .wait_for("document.querySelector('#history tbody tr')", MINUTE)
        .await;
    browser
        .eval("Number(document.querySelector('#history tbody tr').dataset.id)")
        .await
        .as_i64()
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_operator_builds_runs_watches_opens_overlays_and_stops_runs() {
    if !devtools::available() {
        return;
    }
    let dir = scratch("browser");
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    let data = dir.join("data");
    std::fs::create_dir_all(&data).unwrap();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let server = tokio::spawn(async move {
        let store = flexarm_web::store::RunStore::open(&data).unwrap();
        flexarm_web::api::serve(listener, store, flexarm_web::lab::Lab::thesis(), async {
            let _ = stopped.await;
        })
        .await
        .unwrap()
    });
    let mut b = Browser::open(&format!("http://{address}/"), &dir.join("profile"), 1400, 3000).await;
    b.wait_for("document.body.dataset.ready === 'yes'", MINUTE).await;
    let loaded_ms = b
        .eval("performance.getEntriesByType('navigation')[0].loadEventEnd")
        .await;
    let ready_ms = b.eval("window.flexarmLoadedMs").await;
    eprintln!("page loaded in {loaded_ms} ms, its data from the API {ready_ms} ms later");

    // A motion from primitives: a joint step 10° of the base, then a hold; checked.
    b.click("[data-add=step]").await;
    b.click("[data-add=hold]").await;
    b.click("#check").await;
    b.wait_for(
        "document.querySelector('#check-result').textContent.startsWith('✓')",
        MINUTE,
    )
    .await;
    let preview = b.eval("builder.lastPreview()").await;
    let base = preview["angles_deg"][0].as_array().unwrap();
    assert_eq!(base.first().unwrap().as_f64().unwrap(), 0.0);
    assert!(
        (base.last().unwrap().as_f64().unwrap() - 10.0).abs() < 1e-9,
        "{preview}"
    );
    assert_eq!(preview["segments"].as_array().unwrap().len(), 2);
    assert_eq!(
        b.eval("document.querySelectorAll('#limits tr').length").await,
        4,
        "a row per joint under the header"
    );

    // Run it live under GS-LQR (1 kHz): the plots update as samples arrive.
    b.click("#use-motion").await;
    b.eval("document.querySelector('#controller').value = 'gs-lqr'")
        .await;
    b.click("#go").await;
    b.wait_for(
        "!document.querySelector('#estop').disabled && flexarmStats.samples > 0",
        MINUTE,
    )
    .await;
    let draws = b.eval("flexarmStats.draws").await.as_u64().unwrap();
    b.wait_for(&format!("flexarmStats.draws > {draws}"), MINUTE).await;
    screenshot(&mut b, "operator-page-live.png").await;
    b.wait_for(
        "document.querySelector('#state').textContent.startsWith('ended')",
        2 * MINUTE,
    )
    .await;
    let stats = b.eval("flexarmStats").await;
    eprintln!("live plot: {stats}");
    let first = newest_run(&mut b).await;
    // GS-LQR's estimate drawn: the four deflections plotted, the arm in 3D deflected by it.
    b.wait_for(
        &format!("document.querySelector('#run-section').dataset.run == {first}"),
        MINUTE,
    )
    .await;
    assert_eq!(b.eval("plots.estimates.plot.series.length").await, 1 + 4);
    b.wait_for("armView.last[1] && armView.last[1].deflected", MINUTE)
        .await;
    let stored = b
        .eval(&format!("fetch('/api/runs/{first}').then((r) => r.json())"))
        .await;
    assert_eq!(stored["test"], "motion");
    assert_eq!(stored["ending"], "finished");
    assert_eq!(stored["request"]["motion"]["segment"][0]["to_deg"][0], 10.0);
    // Every cycle's sample reached the page, from its first batch to the last cycle.
    let cycles = stored["outcome"]["cycles"].as_u64().unwrap();
    assert_eq!(stats["gaps"], 0, "{stats}");
    assert_eq!(stats["lastCycle"].as_u64().unwrap() + 1, cycles, "{stats}");
    assert_eq!(
        stats["samples"].as_u64().unwrap(),
        cycles - stats["firstCycle"].as_u64().unwrap(),
        "{stats}"
    );

    // A second run at once (not live), then the first opened from the history.
    b.click("#live").await;
    b.click("#go").await;
    b.wait_for(
        &format!("Number(document.querySelector('#history tbody tr').dataset.id) > {first}"),
        2 * MINUTE,
    )
    .await;
    let second = newest_run(&mut b).await;
    b.click(&format!("#history tr[data-id='{first}'] button.open"))
        .await;
    b.wait_for(
        &format!("document.querySelector('#run-section').dataset.run == {first}"),
        MINUTE,
    )
    .await;

    // Both ticked into set A and overlaid: three joints of each run on one time axis.
    b.click(&format!("#history tr[data-id='{first}'] .set-a")).await;
    b.click(&format!("#history tr[data-id='{second}'] .set-a")).await;
    b.click("#overlay").await;
    b.wait_for("document.querySelector('#chart-overlay').dataset.runs", MINUTE)
        .await;
    let overlaid = b
        .eval("document.querySelector('#chart-overlay').dataset.runs")
        .await;
    let mut ids: Vec<i64> = overlaid
        .as_str()
        .unwrap()
        .split(',')
        .map(|id| id.parse().unwrap())
        .collect();
    ids.sort();
    assert_eq!(ids, [first, second]);
    assert_eq!(b.eval("overlayPlot.plot.series.length").await, 1 + 2 * 3);
    // The two runs are the same motion under the same controller: their
    // base joints end at the step's 10° (within the steady-state error of Table 11.2's order).
    let ends = b
        .eval("overlayPlot.plot.data.slice(1).filter((_, i) => i % 3 === 0).map((s) => s.filter((v) => v !== null).pop())")
        .await;
    for end in ends.as_array().unwrap() {
        assert!((end.as_f64().unwrap().to_degrees() - 10.0).abs() < 0.5, "{ends}");
    }
    screenshot(&mut b, "operator-page.png").await;

    // A third, live and long, stopped by the E-stop button.
    b.click("#live").await;
    b.eval("document.querySelector('#duration').value = 20").await;
    b.click("#go").await;
    b.wait_for(
        "!document.querySelector('#estop').disabled && flexarmStats.samples > 100",
        MINUTE,
    )
    .await;
    b.click("#estop").await;
    b.wait_for(
        "document.querySelector('#state').textContent === 'ended: tripped'",
        MINUTE,
    )
    .await;
    // The safety chain's events were shown as they came: the E-stop's fault and the stop.
    let events = b.eval("document.querySelector('#events').textContent").await;
    assert!(
        events
            .as_str()
            .unwrap()
            .contains("emergency-stop — the arm was stopped"),
        "{events}"
    );
    b.wait_for(
        &format!("Number(document.querySelector('#history tbody tr').dataset.id) > {second}"),
        MINUTE,
    )
    .await;
    let third = newest_run(&mut b).await;
    let stored = b
        .eval(&format!("fetch('/api/runs/{third}').then((r) => r.json())"))
        .await;
    assert_eq!(stored["outcome"]["faults"][0]["cause"]["kind"], "emergency-stop");
    assert!(stored["outcome"]["cycles"].as_u64().unwrap() < 20_000);

    // The comparison of Chapter 11 from the page (one repeat of PD at the
    // nominal payload, short runs), its report shown with its figures, and a modal map drawn.
    b.eval(
        "document.querySelectorAll('#reports-compare input[name=controller]').forEach((c) => { c.checked = c.value === 'pd'; });\
         document.querySelector('#reports-compare input[name=repeats]').value = 1;\
         document.querySelector('#reports-compare input[name=payloads_kg]').value = '0';\
         document.querySelector('#reports-compare input[name=duration_s]').value = 1.5;",
    )
    .await;
    b.click("#reports-go").await;
    b.wait_for(
        "document.querySelector('#reports-list tbody button[data-report]')",
        2 * MINUTE,
    )
    .await;
    b.click("#reports-list tbody button[data-report]").await;
    b.wait_for(
        "(() => { const d = document.querySelector('#reports-frame').contentDocument; return d && d.querySelectorAll('svg').length > 0; })()",
        MINUTE,
    )
    .await;
    b.click("#reports-map-go").await;
    b.wait_for(
        "document.querySelector('#reports-map-img').naturalWidth > 0",
        MINUTE,
    )
    .await;

    // A modal test from the page (hammer blows at the bent arm, out of its
    // plane), stored and shown with its stabilisation diagram.
    b.eval(
        "const f = document.querySelector('#identify-form');\
         f.at_deg.value = '0, 45, 90'; f.excitation.value = 'hammer'; f.direction.value = 'z';",
    )
    .await;
    b.click("#identify-go").await;
    b.wait_for(
        "(() => { const d = document.querySelector('#identify-frame').contentDocument; return d && d.querySelectorAll('svg').length > 0; })()",
        MINUTE,
    )
    .await;
    let listed = b
        .eval("document.querySelectorAll('#identify-list tbody button[data-identification]').length")
        .await;
    assert_eq!(listed, 1);
    b.eval("document.querySelector('#identify').scrollIntoView()")
        .await;
    screenshot(&mut b, "operator-page-identify.png").await;
    drop(b);
    let _ = stop.send(());
    server.await.unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}
