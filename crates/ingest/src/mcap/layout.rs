//! What the three message decoders (ROS 2 CDR, protobuf, JSON) share: the numeric signals a
//! message layout holds, the rules that pick a message's time and an array's sample rate, and
//! the buffer one decoded message is written into.
//!
//! **Signals.** Every numeric field (integers and floats; not bool, byte, char, enum or
//! string) reachable from the message through single nested messages is a signal, named by its
//! dotted path (`linear_acceleration.z`). An array of numbers (`float32[]`, `float64[<=N]`,
//! `repeated double`, a JSON array) is one signal whose messages are blocks of samples. A
//! ROS 2 fixed-size array of at most [`MAX_ELEMENT_ARRAY`] numbers (`float64[9]` covariances,
//! `float64[3]` vectors) is a vector, not a time series: each element is a scalar signal
//! `name[i]`; a longer fixed-size array is a block. Fields inside arrays of messages are not
//! signals. The fields that give the time or an array's rate are not signals either.
//!
//! **Time** ([`StampRule`]): in this order, the first the layout has:
//! 1. `header.stamp` where the message has a header (`std_msgs/Header` in ROS 2) whose
//!    `stamp` is a time value;
//! 2. a top-level `stamp` or `timestamp` field that is a time value;
//! 3. a top-level integer field named one of [`NS_FIELDS`] (ns since the epoch, as bogieval's
//!    own `t0_ns`);
//! 4. else the message's `log_time`.
//!
//! A time value is `builtin_interfaces/Time` (`sec`, `nanosec`) in ROS 2,
//! `google.protobuf.Timestamp` (`seconds`, `nanos`) in protobuf, and in JSON an object with
//! a seconds member (`sec`, `secs`, `seconds`) and a nanoseconds member (`nanosec`, `nsec`,
//! `nsecs`, `nanos`). The time of an array message is the time of its first sample.
//!
//! **Rate of an array** ([`RATE_FIELDS`]): a numeric scalar field beside the array (in the
//! same message, else at the top level) named one of [`RATE_FIELDS`] gives the rate in Hz,
//! message by message. Without one the rate is estimated from the stamps (see `rate.rs`).

/// Longest ROS 2 fixed-size numeric array taken as a vector of scalar signals `name[i]`
/// rather than as a block of samples.
pub(crate) const MAX_ELEMENT_ARRAY: usize = 16;

/// Names of a top-level integer field holding the message's time in ns since the epoch.
pub(crate) const NS_FIELDS: [&str; 4] = ["t0_ns", "stamp_ns", "timestamp_ns", "time_ns"];

/// Names of a field holding an array's sample rate in Hz (compared case-insensitively).
pub(crate) const RATE_FIELDS: [&str; 8] = [
    "rate_hz",
    "sample_rate_hz",
    "sample_rate",
    "sampling_rate",
    "sampling_frequency",
    "sample_frequency",
    "frequency_hz",
    "rate",
];

/// Names of the seconds and nanoseconds members of a JSON time object.
pub(crate) const JSON_SEC: [&str; 3] = ["sec", "secs", "seconds"];
pub(crate) const JSON_NSEC: [&str; 4] = ["nanosec", "nsec", "nsecs", "nanos"];

/// Whether a signal is one value per message or a block of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Shape {
    Scalar,
    Array,
}

/// One numeric signal of a message layout.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct FieldSignal {
    /// Dotted path (`linear_acceleration.z`, `orientation_covariance[4]`, `values`).
    pub path: String,
    pub shape: Shape,
    /// The type as the schema writes it (`float32[]`, `repeated double`, `number`).
    pub type_name: String,
    /// Path of the field that gives this array's rate, Hz, if the layout has one.
    pub rate_field: Option<String>,
    /// A unit the schema gives the field (JSON schema `unit`), if any.
    pub unit: Option<String>,
    /// Number of values per message when the schema fixes it (1 for a scalar).
    pub fixed_len: Option<usize>,
}

impl FieldSignal {
    pub(crate) fn scalar(path: String, type_name: String) -> Self {
        FieldSignal {
            path,
            shape: Shape::Scalar,
            type_name,
            rate_field: None,
            unit: None,
            fixed_len: Some(1),
        }
    }

    pub(crate) fn array(path: String, type_name: String, fixed_len: Option<usize>) -> Self {
        FieldSignal {
            path,
            shape: Shape::Array,
            type_name,
            rate_field: None,
            unit: None,
            fixed_len,
        }
    }
}

/// Which field gives a message's time (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum StampRule {
    /// A time value at this path (`header.stamp`, `stamp`, `timestamp`).
    Time(String),
    /// An integer of ns at this top-level field.
    Nanos(String),
    /// The message's `log_time`.
    LogTime,
}

impl StampRule {
    /// How `inspect` says it.
    pub(crate) fn describe(&self) -> String {
        match self {
            StampRule::Time(p) => p.clone(),
            StampRule::Nanos(p) => format!("{p} (ns)"),
            StampRule::LogTime => "log_time".into(),
        }
    }

    /// The fields the rule uses, so they are not listed as signals.
    pub(crate) fn path(&self) -> Option<&str> {
        match self {
            StampRule::Time(p) | StampRule::Nanos(p) => Some(p),
            StampRule::LogTime => None,
        }
    }
}

/// Whether `path` is the stamp field or inside it.
pub(crate) fn under(path: &str, prefix: &str) -> bool {
    path == prefix
        || (path.len() > prefix.len()
            && path.starts_with(prefix)
            && path.as_bytes()[prefix.len()] == b'.')
}

/// Whether a dotted field path can name member `name`: an empty name, or one with a `.` in it,
/// would read as another path (`{"": {"t": 1}}` as `t`), so such members are not signals.
pub(crate) fn nameable(name: &str) -> bool {
    !name.is_empty() && !name.contains('.')
}

/// The dotted path of member `name` under `prefix`.
pub(crate) fn join(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

/// Finish a layout's signal list: drop the fields the stamp rule uses, pick each array's rate
/// field and drop those too.
pub(crate) fn settle(signals: &mut Vec<FieldSignal>, stamp: &StampRule) {
    if let Some(p) = stamp.path() {
        signals.retain(|s| !under(&s.path, p));
    }
    let rate_fields = assign_rate_fields(signals);
    signals.retain(|s| !rate_fields.contains(&s.path));
}

/// The decoder targets of a stamp rule whose time values have seconds members named `sec`
/// and nanoseconds members named `nsec`.
pub(crate) fn stamp_targets(
    stamp: &StampRule,
    sec: &[&str],
    nsec: &[&str],
) -> Vec<(String, Target)> {
    match stamp {
        StampRule::Time(p) => sec
            .iter()
            .map(|k| (format!("{p}.{k}"), Target::StampSec))
            .chain(nsec.iter().map(|k| (format!("{p}.{k}"), Target::StampNsec)))
            .collect(),
        StampRule::Nanos(p) => vec![(p.clone(), Target::StampNs)],
        StampRule::LogTime => vec![],
    }
}

/// Pick each array's rate field: a scalar in the same parent message named one of
/// [`RATE_FIELDS`], else one at the top level. Returns the paths used as rate fields.
fn assign_rate_fields(signals: &mut [FieldSignal]) -> Vec<String> {
    let scalars: Vec<String> = signals
        .iter()
        .filter(|s| s.shape == Shape::Scalar)
        .map(|s| s.path.clone())
        .collect();
    let parent = |p: &str| p.rfind('.').map_or("", |i| &p[..i]).to_string();
    let leaf = |p: &str| p.rfind('.').map_or(p, |i| &p[i + 1..]).to_string();
    let mut used = Vec::new();
    for s in signals.iter_mut().filter(|s| s.shape == Shape::Array) {
        let par = parent(&s.path);
        let pick = |par: &str| {
            RATE_FIELDS.iter().find_map(|r| {
                scalars
                    .iter()
                    .find(|c| parent(c) == par && leaf(c).eq_ignore_ascii_case(r))
            })
        };
        let found = pick(&par).or_else(|| pick("")).cloned();
        if let Some(f) = &found
            && !used.contains(f)
        {
            used.push(f.clone());
        }
        s.rate_field = found;
    }
    used
}

/// The values of one wanted signal in one message.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct FieldOut {
    /// The values (one for a scalar); empty when the message lacks the field.
    pub values: Vec<f64>,
    /// The value of the array's rate field in this message, Hz.
    pub rate_hz: Option<f64>,
}

/// One decoded message: the wanted signals' values, in the order they were asked for.
/// Reused from message to message, so decoding allocates nothing once warm.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Decoded {
    /// The message's own time, ns, when its layout has one and the message holds it.
    pub stamp_ns: Option<i128>,
    pub fields: Vec<FieldOut>,
}

impl Decoded {
    /// Empty it for a message with `n` wanted signals.
    pub(crate) fn reset(&mut self, n: usize) {
        self.stamp_ns = None;
        self.fields.resize_with(n, FieldOut::default);
        for f in &mut self.fields {
            f.values.clear();
            f.rate_hz = None;
        }
    }
}

/// What a decoder needs for each wanted signal: where its values go, and where its rate
/// field's value goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Target {
    /// The values of wanted signal `i`.
    Value(u16),
    /// The rate, Hz, of wanted signal `i` (an array).
    Rate(u16),
    /// The seconds, nanoseconds or whole ns of the stamp.
    StampSec,
    StampNsec,
    StampNs,
}

/// A message layout of one schema: its signals, its time rule, and decoders for a chosen set
/// of its signals.
pub(crate) trait Layout: Send + Sync {
    /// The schema encoding it came from (`ros2msg`, `protobuf`, `jsonschema`, `json`).
    fn encoding(&self) -> &'static str;
    fn signals(&self) -> &[FieldSignal];
    fn stamp(&self) -> &StampRule;
    /// A decoder of the signals `wanted` (indices into [`Layout::signals`]) and the stamp.
    fn decoder(&self, wanted: &[usize]) -> Box<dyn MessageDecoder>;
}

/// Decodes one message's payload into a [`Decoded`] (already [`Decoded::reset`]).
pub(crate) trait MessageDecoder: Send {
    fn decode(&mut self, payload: &[u8], out: &mut Decoded) -> Result<(), String>;
}

/// The targets of a decoder for `wanted`: (path, target) for each wanted signal, its rate
/// field, and the stamp's parts given as (path, target) by `stamp_parts`.
pub(crate) fn targets(
    signals: &[FieldSignal],
    wanted: &[usize],
    stamp_parts: &[(String, Target)],
) -> Vec<(String, Target)> {
    let mut t: Vec<(String, Target)> = stamp_parts.to_vec();
    for (k, &i) in wanted.iter().enumerate() {
        let s = &signals[i];
        t.push((s.path.clone(), Target::Value(k as u16)));
        if let Some(r) = &s.rate_field {
            t.push((r.clone(), Target::Rate(k as u16)));
        }
    }
    t
}

/// Combine stamp parts into ns.
pub(crate) fn stamp_ns(sec: i128, nsec: i128) -> i128 {
    sec * 1_000_000_000 + nsec
}
