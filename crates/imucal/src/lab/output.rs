//! A finished lab as files: every figure rendered once per format (the report embeds the
//! very bytes of the figure's own file), the renderings shared out over the machine's cores,
//! then every file written atomically, several at a time.
//!
//! The bytes do not depend on the number of threads: each file is rendered by one thread
//! from the lab alone, and the files are put together in a fixed order.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use crate::lab::file::render;
pub use crate::lab::file::LabFile;
use crate::lab::Lab;
use crate::plot::keeping_canvas;
use crate::threads::spawn_or_run;
use crate::{Error, Result};

/// Files written at the same time: writing is mostly waiting for the disk to sync each file,
/// so more writers than cores keep it busy.
const WRITERS: usize = 8;

/// The number of threads the machine runs at once (1 when it cannot tell).
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Every file of `lab`, in this order: `STEM.png` and `STEM.svg` for each figure, the
/// calibration files, `report.html` and `summary.json`. The figures are rendered on up to
/// `threads` threads (at least one); the bytes are the same for any number.
///
/// Errors: a figure that cannot be rendered (named by its file).
pub fn files(lab: &Lab, threads: usize) -> Result<Vec<LabFile>> {
    let mut jobs: Vec<(usize, bool)> = (0..lab.figures.len())
        .flat_map(|k| [(k, true), (k, false)])
        .collect();
    let name = |&(k, png): &(usize, bool)| {
        format!("{}.{}", lab.figures[k].0, if png { "png" } else { "svg" })
    };
    // Longest first, so no thread is left with a big figure at the end: PNGs before SVGs
    // (rasterising and compressing is the larger part), larger images first.
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&j| {
        let (k, png) = jobs[j];
        let f = &lab.figures[k].1;
        (
            !png,
            std::cmp::Reverse(u64::from(f.width) * u64::from(f.height)),
            j,
        )
    });
    let rendered = par_map(&order, threads, |&j| {
        let (k, png) = jobs[j];
        let (stem, fig) = &lab.figures[k];
        match lab.rendered(&name(&jobs[j])) {
            Some(f) => Ok((f.bytes.clone(), f.took)),
            None => render(stem, fig, png).map(|f| (f.bytes, f.took)),
        }
    });
    let mut done: Vec<Option<(Vec<u8>, Duration)>> = vec![None; jobs.len()];
    for (&j, r) in order.iter().zip(rendered) {
        done[j] = Some(r.map_err(|e| named(e, &name(&jobs[j])))?);
    }
    let mut out: Vec<LabFile> = jobs
        .drain(..)
        .zip(done)
        .map(|(job, d)| {
            let (bytes, took) = d.unwrap_or_default();
            LabFile {
                name: name(&job),
                bytes,
                took,
            }
        })
        .collect();
    let start = Instant::now();
    let report = {
        let lookup = |key: &str, png: bool| {
            let want = format!("{key}.{}", if png { "png" } else { "svg" });
            out.iter()
                .find(|f| f.name == want)
                .map(|f| f.bytes.as_slice())
        };
        lab.report.to_html_with(&lookup)?
    };
    for (name, file) in &lab.calfiles {
        out.push(LabFile {
            name: name.clone(),
            bytes: file.to_json().into_bytes(),
            took: Duration::ZERO,
        });
    }
    out.push(LabFile {
        name: "report.html".into(),
        bytes: report.into_bytes(),
        took: start.elapsed(),
    });
    let json = serde_json::to_string_pretty(&lab.summary)
        .map_err(|e| Error::Input(format!("summary.json: {e}")))?;
    out.push(LabFile {
        name: "summary.json".into(),
        bytes: (json + "\n").into_bytes(),
        took: Duration::ZERO,
    });
    Ok(out)
}

/// Writes each file into `dir`, a directory made for this run alone, which then takes the
/// output directory's place whole (so readers see the earlier run or the complete new one):
/// each file is created new (an existing file is an error, never replaced), several at a
/// time, and not synced to disk one by one (each sync waits for the disk: they were most of
/// the writing time).
///
/// Errors: the first file (in the list's order) that could not be written.
pub fn write_new_files(files: &[LabFile], dir: &Path) -> Result<()> {
    let written = par_map(files, WRITERS, |f| {
        let path = dir.join(&f.name);
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
            .and_then(|mut out| std::io::Write::write_all(&mut out, &f.bytes))
            .map_err(|e| Error::io(&path, e))
    });
    written.into_iter().collect::<Result<Vec<()>>>()?;
    Ok(())
}

/// `f` of every item, on up to `threads` threads taking the next item as they finish one;
/// the results in the items' order. Each thread keeps its PNG pixel buffer from one item to
/// the next and frees it at the end ([`keeping_canvas`]).
fn par_map<T: Sync, R: Send>(items: &[T], threads: usize, f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let threads = threads.clamp(1, items.len().max(1));
    if threads == 1 {
        return keeping_canvas(|| items.iter().map(f).collect());
    }
    let next = AtomicUsize::new(0);
    let work = || {
        keeping_canvas(|| {
            let mut done = Vec::new();
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else {
                    return done;
                };
                done.push((i, f(item)));
            }
        })
    };
    let mut all: Vec<(usize, R)> = std::thread::scope(|s| {
        let others: Vec<_> = (1..threads).map(|_| spawn_or_run(s, work)).collect();
        let mut all = work();
        for h in others {
            all.extend(h.join());
        }
        all
    });
    all.sort_by_key(|(i, _)| *i);
    all.into_iter().map(|(_, r)| r).collect()
}

/// A rendering error named by the file it was for.
fn named(e: Error, file: &str) -> Error {
    match e {
        Error::Io { source, .. } => Error::io(PathBuf::from(file), source),
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `lab` with every calibration file created at one fixed time, as `SOURCE_DATE_EPOCH`
    /// fixes it for a run (set for the whole process, it cannot be set in a test among others).
    fn dated_alike(mut lab: Lab) -> Lab {
        for (_, cal) in &mut lab.calfiles {
            cal.provenance.created = crate::calfile::rfc3339_from_unix(1_781_222_400);
        }
        lab
    }

    /// Rendering on several threads gives the bytes of a one-thread run, file for file; the
    /// report embeds the figures' own files; and two runs of the lab (each with its steps on
    /// two threads) give the same files.
    #[test]
    fn parallel_rendering_gives_the_bytes_of_one_thread() {
        let lab = crate::lab::builtin::run(&mut |_| {}).expect("the built-in lab runs");
        let one = files(&lab, 1).expect("renders");
        for threads in [2, 3, 8] {
            let many = files(&lab, threads).expect("renders");
            assert_eq!(many.len(), one.len());
            for (a, b) in one.iter().zip(&many) {
                assert_eq!(a.name, b.name);
                assert!(
                    a.bytes == b.bytes,
                    "{} differs with {threads} threads",
                    a.name
                );
            }
        }
        // Each figure's files are what rendering it alone gives.
        for (stem, fig) in &lab.figures {
            let get = |ext: &str| {
                let name = format!("{stem}.{ext}");
                &one.iter().find(|f| f.name == name).expect("listed").bytes
            };
            assert!(*get("png") == fig.to_png().unwrap(), "{stem}.png");
            assert!(
                *get("svg") == fig.to_svg().unwrap().into_bytes(),
                "{stem}.svg"
            );
        }
        let names: Vec<&str> = one.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names.len(), 2 * 10 + 10 + 2, "{names:?}");
        assert_eq!(names[names.len() - 2..], ["report.html", "summary.json"]);
        // The report's tumble image is the tumble's PNG file, its ellipse the SVG file.
        let file = |name: &str| &one.iter().find(|f| f.name == name).expect("listed").bytes;
        let html = String::from_utf8(file("report.html").clone()).unwrap();
        assert!(html.contains(&crate::report::html::base64(file("tumble_accel.png"))));
        let svg = String::from_utf8(file("ellipse.svg").clone()).unwrap();
        let drawing = &svg[svg.find("<rect").expect("a background")..];
        assert!(
            html.contains(drawing),
            "the report lacks ellipse.svg's drawing"
        );
        let first = files(&dated_alike(lab), 1).expect("renders");
        let again = crate::lab::builtin::run(&mut |_| {}).expect("runs");
        let again = files(&dated_alike(again), 2).expect("renders");
        assert_eq!(first.len(), again.len());
        for (a, b) in first.iter().zip(&again) {
            assert!(
                a.name == b.name && a.bytes == b.bytes,
                "two runs differ in {}",
                a.name
            );
        }
    }

    /// Files land with their bytes, several at a time; a file already there is an error and
    /// keeps its bytes (never replaced).
    #[test]
    fn new_files_are_written_and_never_replace_one() {
        let dir = std::env::temp_dir().join(format!("imucal-new-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let files: Vec<LabFile> = (0..20)
            .map(|k| LabFile {
                name: format!("f{k}.txt"),
                bytes: vec![b'a' + k as u8; 1000 * k],
                took: Duration::ZERO,
            })
            .collect();
        write_new_files(&files, &dir).expect("writes");
        for f in &files {
            assert_eq!(
                std::fs::read(dir.join(&f.name)).unwrap(),
                f.bytes,
                "{}",
                f.name
            );
        }
        let again = [LabFile {
            name: "f3.txt".into(),
            bytes: b"new".to_vec(),
            took: Duration::ZERO,
        }];
        let e = write_new_files(&again, &dir).unwrap_err();
        assert!(e.to_string().contains("f3.txt"), "{e}");
        assert_eq!(std::fs::read(dir.join("f3.txt")).unwrap(), files[3].bytes);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn par_map_keeps_the_order_for_any_number_of_threads() {
        let items: Vec<u64> = (0..37).collect();
        let one = par_map(&items, 1, |x| x * x);
        for threads in [2, 3, 8, 100] {
            assert_eq!(par_map(&items, threads, |x| x * x), one);
        }
        assert!(par_map(&[] as &[u64], 4, |x| *x).is_empty());
    }
}
