//! The full-screen terminal view of `imucal live` (see "The terminal view" in `docs/live.md`).
//!
//! [`render`] is a pure function from a [`Snapshot`] to lines of text with a tone per
//! span (so the layout is tested without a terminal); [`View`] puts those lines on the
//! alternate screen in one synchronized write per frame (no flicker) and reads the keys.
//! Its [`Guard`] restores the terminal when dropped: at the normal end, on an error, on a
//! panic (unwinding) and after q / Ctrl-C.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};
use crossterm::style::{Color, Print, ResetColor, SetForegroundColor};
use crossterm::{cursor, terminal, QueueableCommand};
use imucal::live::motioncal::SEND_CAL;
use imucal::live::{Control, Request, Snapshot, State};
use imucal::sphere::{region_bounds, REGIONS};

/// The mark of a region with no sample.
pub const EMPTY: char = '.';
/// The mark of a region with one sample (MotionCal counts it 0.2 of a gap).
pub const SPARSE: char = '+';
/// The mark of a region with two samples or more.
pub const FILLED: char = '#';

/// Columns of the coverage map (longitude 0..360 degrees from +x towards +y).
const MAP_COLUMNS: usize = 34;
/// Where the figures start when they fit beside the map.
const PANEL_AT: usize = MAP_COLUMNS + 4;
/// The widest figure line.
const PANEL_WIDTH: usize = 42;
/// The shortest time between two frames (a `--fast` replay updates far more often).
const FRAME_INTERVAL: Duration = Duration::from_millis(50);

/// How a span is coloured (when the terminal shows colours).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tone {
    /// The terminal's own colour.
    Plain,
    /// A limit met, a filled region.
    Good,
    /// A limit not met, an empty region.
    Bad,
    /// A region with one sample.
    Sparse,
    /// Labels and keys.
    Dim,
}

/// One line of the view: spans of text with their tones.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Line(pub Vec<(Tone, String)>);

impl Line {
    fn plain(s: impl Into<String>) -> Line {
        Line(vec![(Tone::Plain, s.into())])
    }

    fn push(mut self, tone: Tone, s: impl Into<String>) -> Line {
        self.0.push((tone, s.into()));
        self
    }

    /// The line's text without tones.
    #[cfg(test)]
    pub fn text(&self) -> String {
        self.0.iter().map(|(_, s)| s.as_str()).collect()
    }

    fn chars(&self) -> usize {
        self.0.iter().map(|(_, s)| s.chars().count()).sum()
    }

    /// The line cut to `width` characters.
    fn cut(mut self, width: usize) -> Line {
        let mut left = width;
        for (_, s) in &mut self.0 {
            let n = s.chars().count();
            if n > left {
                *s = s.chars().take(left).collect();
            }
            left -= s.chars().count();
        }
        self.0.retain(|(_, s)| !s.is_empty());
        self
    }

    /// The line padded with spaces to `width` characters, then `other` appended.
    fn beside(mut self, width: usize, other: Line) -> Line {
        let pad = width.saturating_sub(self.chars());
        self.0.push((Tone::Plain, " ".repeat(pad)));
        self.0.extend(other.0);
        self
    }
}

/// The mark of a region with `n` samples.
pub fn mark(n: u64) -> char {
    match n {
        0 => EMPTY,
        1 => SPARSE,
        _ => FILLED,
    }
}

/// The coverage map: one row per latitude band of the equal-area regions (the `+z` cap on
/// top, the `-z` cap at the bottom), `columns` cells per row, cell `c` showing the region
/// of its band that holds the longitude `(c + 0.5) / columns * 360` degrees (from `+x`
/// towards `+y`). With `columns >= 17` (the widest band) every region has a cell.
pub fn map_rows(regions: &[u64], columns: usize) -> Vec<Vec<char>> {
    let mut rows: Vec<Vec<usize>> = Vec::new();
    let mut band = f64::NAN;
    for r in 0..REGIONS {
        let ((_, z_high), _) = region_bounds(r);
        if z_high != band {
            band = z_high;
            rows.push(Vec::new());
        }
        if let Some(row) = rows.last_mut() {
            row.push(r);
        }
    }
    rows.iter()
        .map(|band| {
            (0..columns)
                .map(|c| {
                    let lon = (c as f64 + 0.5) / columns as f64 * 360.0;
                    let r = band
                        .iter()
                        .copied()
                        .find(|&r| {
                            let (_, (lo, hi)) = region_bounds(r);
                            lon >= lo && lon < hi
                        })
                        .unwrap_or(band[band.len() - 1]);
                    mark(regions.get(r).copied().unwrap_or(0))
                })
                .collect()
        })
        .collect()
}

fn tone_of(c: char) -> Tone {
    match c {
        EMPTY => Tone::Bad,
        SPARSE => Tone::Sparse,
        _ => Tone::Good,
    }
}

fn met_words(met: bool) -> (Tone, &'static str) {
    if met {
        (Tone::Good, "met")
    } else {
        (Tone::Bad, "not met")
    }
}

fn state_words(s: State) -> &'static str {
    match s {
        State::Collecting => "collecting",
        State::Good => "good",
        State::Stopped => "stopped",
        State::Timeout => "timed out",
        State::Samples => "samples reached",
    }
}

/// The map's lines: a title, the bands with their `z` labels, the longitude scale.
fn map_lines(s: &Snapshot) -> Vec<Line> {
    let rows = map_rows(&s.regions, MAP_COLUMNS);
    let last = rows.len().saturating_sub(1);
    let mut lines = vec![Line(vec![(
        Tone::Dim,
        format!("   {FILLED} filled  {SPARSE} one sample  {EMPTY} empty"),
    )])];
    for (j, row) in rows.iter().enumerate() {
        let label = match j {
            0 => "+z ",
            _ if j == last => "-z ",
            _ => "   ",
        };
        let mut line = Line(vec![(Tone::Dim, label.to_string())]);
        // One span per run of equal marks: fewer colour changes to send per frame.
        for &c in row {
            match line.0.last_mut() {
                Some((tone, run)) if *tone == tone_of(c) && run.ends_with(c) => run.push(c),
                _ => line.0.push((tone_of(c), c.to_string())),
            }
        }
        lines.push(line);
    }
    let mut scale = [' '; MAP_COLUMNS];
    for (deg, name) in [(0.0, "+x"), (90.0, "+y"), (180.0, "-x"), (270.0, "-y")] {
        let at = (deg / 360.0 * MAP_COLUMNS as f64) as usize;
        for (k, ch) in name.chars().enumerate() {
            if let Some(cell) = scale.get_mut(at + k) {
                *cell = ch;
            }
        }
    }
    lines.push(Line(vec![(
        Tone::Dim,
        format!("   {}", scale.iter().collect::<String>()),
    )]));
    lines
}

/// The figures: samples, gaps, the running fit, MotionCal's four, the criteria.
fn panel_lines(s: &Snapshot) -> Vec<Line> {
    let mut lines = vec![
        Line::plain(format!(
            "samples {}   gaps {:.1} %",
            s.samples, s.gaps_percent
        )),
        Line::plain(format!(
            "bad lines {}   saturated {}",
            s.bad_lines, s.saturated
        )),
    ];
    match &s.fit {
        Some(f) => {
            lines.push(Line::plain(format!(
                "fit: residual {:.2} % of the field",
                f.residual_percent
            )));
            lines.push(Line::plain(format!(
                "     largest rel. std error {:.2} %",
                100.0 * f.max_relative_std
            )));
            lines.push(Line::plain(format!("     {}", f.determinacy)));
        }
        None => lines.push(Line::plain("fit: none yet")),
    }
    let m = &s.motioncal;
    lines.push(Line(vec![(
        Tone::Dim,
        "MotionCal       value   limit".to_string(),
    )]));
    for (k, (name, value)) in [
        ("gaps", m.gaps_percent),
        ("variance", m.variance_percent),
        ("wobble", m.wobble_percent),
        ("fit error", m.fit_error_percent),
    ]
    .into_iter()
    .enumerate()
    {
        let (tone, words) = met_words(value < SEND_CAL[k]);
        lines.push(
            Line::plain(format!(
                "  {name:<10} {value:>6.1} % < {:>3} %  ",
                SEND_CAL[k]
            ))
            .push(tone, words),
        );
    }
    lines.push(Line(vec![(
        Tone::Dim,
        "until good      value   limit".to_string(),
    )]));
    for c in &s.criteria {
        let value = c
            .value
            .map_or_else(|| "     -".to_string(), |v| format!("{v:>6.2}"));
        let (tone, words) = met_words(c.met);
        lines.push(
            Line::plain(format!("  {:<11} {value} <= {:>3}  ", c.name, c.limit)).push(tone, words),
        );
    }
    lines
}

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let width = width.max(1);
    let mut out: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
            out.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        out.push(line);
    }
    out
}

/// The frame for a `width` x `height` terminal: at most `height` lines of at most `width`
/// characters. On top the state and the advice in words, then the map with the figures
/// beside it (below it when the terminal is narrower than 80 columns), the keys last;
/// lines that do not fit are dropped from the bottom of the middle part.
pub fn render(s: &Snapshot, width: usize, height: usize) -> Vec<Line> {
    let mut head = vec![Line::plain(format!(
        "imucal live  {} {}  {:.1} s  ",
        s.sensor,
        s.mode.name(),
        s.t_s
    ))
    .push(
        if s.state == State::Good {
            Tone::Good
        } else {
            Tone::Plain
        },
        state_words(s.state),
    )];
    for l in wrap(&s.advice, width).into_iter().take(2) {
        head.push(Line(vec![(Tone::Sparse, l)]));
    }
    head.push(Line::default());
    let map = map_lines(s);
    let panel = panel_lines(s);
    let body: Vec<Line> = if width >= PANEL_AT + PANEL_WIDTH {
        (0..map.len().max(panel.len()))
            .map(|i| {
                map.get(i)
                    .cloned()
                    .unwrap_or_default()
                    .beside(PANEL_AT, panel.get(i).cloned().unwrap_or_default())
            })
            .collect()
    } else {
        map.into_iter().chain(panel).collect()
    };
    let keys = Line(vec![(
        Tone::Dim,
        "q or Ctrl-C: stop   s: save the calibration so far".to_string(),
    )]);
    let room = height.saturating_sub(head.len() + 1);
    let mut lines: Vec<Line> = head
        .into_iter()
        .chain(body.into_iter().take(room))
        .collect();
    if height > lines.len() {
        lines.push(keys);
    }
    lines.truncate(height);
    lines.into_iter().map(|l| l.cut(width)).collect()
}

/// Whether the view can be shown: standard output and standard error are terminals.
pub fn wanted() -> bool {
    std::io::stdout().is_terminal() && std::io::stderr().is_terminal()
}

/// Restores the terminal when dropped: leaves the alternate screen, shows the cursor,
/// turns raw mode off.
pub struct Guard(());

impl Guard {
    /// Raw mode on, the alternate screen entered, the cursor hidden (and a panic hook that
    /// restores the terminal before the panic's message is printed).
    pub fn enter() -> std::io::Result<Guard> {
        terminal::enable_raw_mode()?;
        let guard = Guard(());
        // A panic's message is printed before the unwinding drops the guard: restore first,
        // so that the message lands on the normal screen and stays readable.
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            restore();
            previous(info);
        }));
        let mut out = std::io::stdout();
        out.queue(terminal::EnterAlternateScreen)?
            .queue(cursor::Hide)?
            .flush()?;
        Ok(guard)
    }
}

/// Leaves the alternate screen, shows the cursor and turns raw mode off; each step is tried
/// even when the one before failed (nothing else can be done about a failure here).
fn restore() {
    let mut out = std::io::stdout();
    let _ = out.queue(ResetColor);
    let _ = out.queue(terminal::LeaveAlternateScreen);
    let _ = out.queue(cursor::Show);
    let _ = out.flush();
    let _ = terminal::disable_raw_mode();
}

impl Drop for Guard {
    fn drop(&mut self) {
        restore();
    }
}

/// The full-screen view on standard output.
pub struct View {
    _guard: Guard,
    colours: bool,
    drawn_at: Option<Instant>,
}

impl View {
    /// Enters the view (see [`Guard::enter`]).
    pub fn enter() -> std::io::Result<View> {
        Ok(View {
            _guard: Guard::enter()?,
            colours: std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()),
            drawn_at: None,
        })
    }

    /// Files the keys pressed since the last call: q and Ctrl-C stop, s saves.
    pub fn keys(&mut self, control: &Control) {
        while event::poll(Duration::ZERO).unwrap_or(false) {
            let Ok(Event::Key(k)) = event::read() else {
                continue;
            };
            if k.kind != KeyEventKind::Press {
                continue;
            }
            match k.code {
                KeyCode::Char('q') | KeyCode::Char('Q') | KeyCode::Esc => {
                    control.request(Request::Stop)
                }
                KeyCode::Char('c') if k.modifiers.contains(KeyModifiers::CONTROL) => {
                    control.request(Request::Stop)
                }
                KeyCode::Char('s') | KeyCode::Char('S') => control.request(Request::Save),
                _ => {}
            }
        }
    }

    /// Draws `s` (at most one frame per 50 ms, and always the last one): the whole
    /// frame in one write, each line cleared to its end, inside a synchronized update.
    pub fn draw(&mut self, s: &Snapshot) -> std::io::Result<()> {
        if s.state == State::Collecting
            && self.drawn_at.is_some_and(|t| t.elapsed() < FRAME_INTERVAL)
        {
            return Ok(());
        }
        self.drawn_at = Some(Instant::now());
        let (w, h) = terminal::size().unwrap_or((80, 24));
        let mut out = std::io::BufWriter::new(std::io::stdout().lock());
        out.queue(terminal::BeginSynchronizedUpdate)?;
        for (row, line) in render(s, usize::from(w), usize::from(h)).iter().enumerate() {
            out.queue(cursor::MoveTo(0, row as u16))?;
            for (tone, text) in &line.0 {
                let colour = match tone {
                    Tone::Plain => None,
                    Tone::Good => Some(Color::Green),
                    Tone::Bad => Some(Color::Red),
                    Tone::Sparse => Some(Color::Yellow),
                    Tone::Dim => Some(Color::DarkGrey),
                };
                match colour.filter(|_| self.colours) {
                    Some(c) => out
                        .queue(SetForegroundColor(c))?
                        .queue(Print(text))?
                        .queue(ResetColor)?,
                    None => out.queue(Print(text))?,
                };
            }
            out.queue(terminal::Clear(terminal::ClearType::UntilNewLine))?;
        }
        out.queue(terminal::Clear(terminal::ClearType::FromCursorDown))?;
        out.queue(terminal::EndSynchronizedUpdate)?;
        out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use imucal::live::motioncal::MotionCal;
    use imucal::live::{Criterion, FitView, Mode};

    /// A snapshot whose regions are `regions`, with figures no layout would make up.
    pub(crate) fn snapshot(regions: Vec<u64>) -> Snapshot {
        Snapshot {
            t_s: 12.5,
            mode: Mode::Tumble,
            sensor: "mag",
            unit: "uT".into(),
            state: State::Collecting,
            samples: 4321,
            bad_lines: 17,
            saturated: 29,
            gaps_percent: 23.0,
            regions,
            motioncal: MotionCal {
                gaps_percent: 31.4,
                variance_percent: 2.71,
                wobble_percent: 5.55,
                fit_error_percent: 1.23,
                send_cal: false,
            },
            fit: Some(FitView {
                residual_percent: 0.87,
                max_relative_std: 0.0456,
                determinacy: "determined".into(),
                offset: [1.0, 2.0, 3.0],
                matrix: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            }),
            criteria: vec![
                Criterion {
                    name: "gaps",
                    value: Some(23.0),
                    limit: 10.0,
                    met: false,
                },
                Criterion {
                    name: "determinacy",
                    value: Some(4.56),
                    limit: 5.0,
                    met: true,
                },
                Criterion {
                    name: "residual",
                    value: None,
                    limit: 3.0,
                    met: false,
                },
            ],
            missing: Some("-z".into()),
            advice: "turn the board so that its -z side faces the field: rotate about x or y"
                .into(),
            poses: None,
            gyro_bias: None,
        }
    }

    /// Regions with 0, 1 or 5 samples by a rule the renderer does not know.
    fn some_regions() -> Vec<u64> {
        (0..REGIONS as u64)
            .map(|r| [0, 1, 5][((r * 7 + r / 3) % 3) as usize])
            .collect()
    }

    #[test]
    fn every_region_has_its_cell_with_its_mark() {
        let regions = some_regions();
        let rows = map_rows(&regions, MAP_COLUMNS);
        assert_eq!(rows.len(), 10);
        // Each region's middle longitude, from its bounds, must fall in a cell showing it.
        let mut band = 0;
        let mut top = region_bounds(0).0 .1;
        for (r, &n) in regions.iter().enumerate() {
            let ((_, z_high), (lo, hi)) = region_bounds(r);
            if z_high != top {
                band += 1;
                top = z_high;
            }
            let c = ((lo + hi) / 2.0 / 360.0 * MAP_COLUMNS as f64) as usize;
            assert_eq!(rows[band][c], mark(n), "region {r}");
        }
        let empty_cells: usize = rows.iter().flatten().filter(|&&c| c == EMPTY).count();
        assert!(empty_cells >= regions.iter().filter(|&&n| n == 0).count());
    }

    #[test]
    fn the_map_marks_exactly_the_empty_regions() {
        // Only region 57 empty: a single '.' run in one band, nowhere else.
        let mut regions = vec![3; REGIONS];
        regions[57] = 0;
        let rows = map_rows(&regions, MAP_COLUMNS);
        let with_empty: Vec<usize> = (0..rows.len())
            .filter(|&j| rows[j].contains(&EMPTY))
            .collect();
        assert_eq!(with_empty.len(), 1);
        let ((z_low, z_high), (lo, hi)) = region_bounds(57);
        let ((_, first_high), _) = region_bounds(0);
        assert!(z_high < first_high && z_low > -1.0);
        let cells: Vec<usize> = (0..MAP_COLUMNS)
            .filter(|&c| rows[with_empty[0]][c] == EMPTY)
            .collect();
        for &c in &cells {
            let lon = (c as f64 + 0.5) / MAP_COLUMNS as f64 * 360.0;
            assert!(
                lon >= lo && lon < hi,
                "cell {c} at {lon} deg outside {lo}..{hi}"
            );
        }
        assert!(!cells.is_empty());
        // Everything full: no empty cell at all.
        let full = map_rows(&[2; REGIONS], MAP_COLUMNS);
        assert!(full.iter().flatten().all(|&c| c == FILLED));
    }

    #[test]
    fn every_figure_and_the_advice_appear_in_80_by_24() {
        let s = snapshot(some_regions());
        let lines = render(&s, 80, 24);
        assert!(lines.len() <= 24);
        assert!(lines.iter().all(|l| l.text().chars().count() <= 80));
        let all: String = lines.iter().map(|l| l.text() + "\n").collect();
        for want in [
            "4321",
            "23.0 %",
            "bad lines 17",
            "saturated 29",
            "0.87 %",
            "4.56 %",
            "determined",
            "31.4 %",
            "2.7 %",
            "5.5 %",
            "1.2 %",
            "<  15 %",
            "< 4.5 %",
            "<   4 %",
            "<   5 %",
            "collecting",
            "-z side faces the field",
            "q or Ctrl-C",
            "s: save",
            "+z",
            "-z",
        ] {
            assert!(all.contains(want), "{want:?} missing from\n{all}");
        }
        for (name, met) in [
            ("gaps", "not met"),
            ("determinacy", "met"),
            ("residual", "not met"),
        ] {
            let line = lines
                .iter()
                .map(Line::text)
                .find(|l| l.contains(&format!("  {name} ")) && l.contains("<="))
                .unwrap();
            assert!(line.trim_end().ends_with(met), "{line}");
        }
        // MotionCal's wobble 5.55 % is over its 4 %: not met; variance 2.71 % under 4.5 %: met.
        let wobble = lines
            .iter()
            .map(Line::text)
            .find(|l| l.contains("wobble"))
            .unwrap();
        assert!(wobble.ends_with("not met"), "{wobble}");
        let variance = lines
            .iter()
            .map(Line::text)
            .find(|l| l.contains("variance"))
            .unwrap();
        assert!(
            variance.ends_with(" met") && !variance.ends_with("not met"),
            "{variance}"
        );
        // The map's ten bands are all there: 10 lines carry 34 map cells after their label.
        let band_lines = lines
            .iter()
            .map(Line::text)
            .filter(|l| {
                let cells: String = l.chars().skip(3).take(MAP_COLUMNS).collect();
                cells.len() == MAP_COLUMNS
                    && cells.chars().all(|c| [EMPTY, SPARSE, FILLED].contains(&c))
            })
            .count();
        assert_eq!(band_lines, 10);
    }

    #[test]
    fn smaller_terminals_get_fewer_and_shorter_lines_with_the_advice_and_keys() {
        let s = snapshot(some_regions());
        for (w, h) in [(60, 20), (40, 12), (20, 5), (1, 1)] {
            let lines = render(&s, w, h);
            assert!(lines.len() <= h, "{w}x{h}");
            assert!(
                lines.iter().all(|l| l.text().chars().count() <= w),
                "{w}x{h}"
            );
            assert!(lines[0].text().starts_with(&"imucal live"[..w.min(11)]));
        }
        let lines = render(&s, 60, 20);
        let all: String = lines.iter().map(|l| l.text() + "\n").collect();
        assert!(all.contains("-z side"), "{all}");
        assert!(lines.last().unwrap().text().starts_with("q or Ctrl-C"));
        assert!(render(&s, 0, 0).is_empty());
    }

    /// A snapshot read back from one line of `--events` (the screenshot's input).
    fn from_event(v: &serde_json::Value) -> Snapshot {
        let f = |k: &str| v[k].as_f64().unwrap();
        let u = |k: &str| v[k].as_u64().unwrap();
        let m = &v["motioncal"];
        let known = |name: &str| -> &'static str {
            ["gaps", "determinacy", "residual"]
                .into_iter()
                .find(|n| *n == name)
                .unwrap()
        };
        let state = match v["state"].as_str().unwrap() {
            "collecting" => State::Collecting,
            "good" => State::Good,
            "timeout" => State::Timeout,
            "samples" => State::Samples,
            _ => State::Stopped,
        };
        Snapshot {
            t_s: f("t_s"),
            mode: Mode::Tumble,
            sensor: if v["sensor"] == "accel" {
                "accel"
            } else {
                "mag"
            },
            unit: v["unit"].as_str().unwrap().into(),
            state,
            samples: u("samples"),
            bad_lines: u("bad_lines"),
            saturated: u("saturated"),
            gaps_percent: f("gaps_percent"),
            regions: v["regions"]
                .as_array()
                .unwrap()
                .iter()
                .map(|n| n.as_u64().unwrap())
                .collect(),
            motioncal: MotionCal {
                gaps_percent: m["gaps_percent"].as_f64().unwrap(),
                variance_percent: m["variance_percent"].as_f64().unwrap(),
                wobble_percent: m["wobble_percent"].as_f64().unwrap(),
                fit_error_percent: m["fit_error_percent"].as_f64().unwrap(),
                send_cal: m["send_cal"].as_bool().unwrap(),
            },
            fit: v["fit"].as_object().map(|x| FitView {
                residual_percent: x["residual_percent"].as_f64().unwrap(),
                max_relative_std: x["max_relative_std"].as_f64().unwrap(),
                determinacy: x["determinacy"].as_str().unwrap().into(),
                offset: [0.0; 3],
                matrix: [[0.0; 3]; 3],
            }),
            criteria: v["criteria"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| Criterion {
                    name: known(c["name"].as_str().unwrap()),
                    value: c["value"].as_f64(),
                    limit: c["limit"].as_f64().unwrap(),
                    met: c["met"].as_bool().unwrap(),
                })
                .collect(),
            missing: v["missing"].as_str().map(String::from),
            advice: v["advice"].as_str().unwrap().into(),
            poses: None,
            gyro_bias: None,
        }
    }

    /// Writes the 80 x 24 frame of the event in `$IMUCAL_TERMINAL_SHOT_EVENT` as plain
    /// text to `$IMUCAL_TERMINAL_SHOT_OUT` (run by `scripts/live-terminal-shot.sh`).
    #[test]
    #[ignore = "run by scripts/live-terminal-shot.sh"]
    fn write_the_terminal_shot() {
        let event = std::env::var("IMUCAL_TERMINAL_SHOT_EVENT").unwrap();
        let out = std::env::var("IMUCAL_TERMINAL_SHOT_OUT").unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(event).unwrap()).unwrap();
        let text: String = render(&from_event(&v), 80, 24)
            .iter()
            .map(|l| l.text().trim_end().to_string() + "\n")
            .collect();
        std::fs::write(out, text).unwrap();
    }
}
