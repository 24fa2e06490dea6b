//! Simulated hosts on this machine, for the multi-host tests: one network namespace per host,
//! all joined to one bridge (a switch in a namespace of its own), and for each agent host a
//! private mount namespace with tmpfs over `/tmp` and `/dev/shm`, so hosts share no iceoryx2
//! world and no scratch files. Needs root; in CI (`CI=true`) a lab that cannot be made fails
//! the test instead of skipping it. Dropping the [`Lab`] kills every host's processes and
//! deletes its namespaces, also when the test fails.

use std::path::Path;
use std::process::{Command, Stdio};

use super::Guard;

/// The private /24 every simulated lab uses (each lab has its own namespaces, so labs of
/// tests running in parallel never see each other).
pub const SUBNET: &str = "10.200.0";

/// Runs `ip` with `args`; returns stderr on failure.
fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .output()
        .map_err(|e| format!("cannot run `ip` (iproute2): {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "`ip {}` failed: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

/// One simulated host: its namespace, address and veth.
pub struct Host {
    /// Its name in the lab (what `temper agent --name` is told).
    pub name: String,
    /// Its network namespace.
    pub netns: String,
    /// Its address on the lab's /24.
    pub addr: String,
    /// Its end of the veth pair (inside `netns`).
    pub veth: String,
}

/// A lab of simulated hosts; everything is torn down on drop.
pub struct Lab {
    tag: String,
    switch: String,
    /// The hosts, in the order given to [`Lab::new`].
    pub hosts: Vec<Host>,
    procs: Vec<Guard>,
}

impl Lab {
    /// Hosts named `names` at `SUBNET.1`, `.2`, …, or None (with the reason printed) when
    /// this machine cannot make namespaces and CI is not set.
    pub fn new(names: &[&str]) -> Option<Self> {
        match Self::try_new(names) {
            Ok(lab) => Some(lab),
            Err(why) if std::env::var("CI").is_ok_and(|v| v == "true") => {
                panic!("CI=true, and the simulated hosts cannot be made: {why}")
            }
            Err(why) => {
                eprintln!("skipped: the simulated hosts cannot be made here: {why}");
                None
            }
        }
    }

    fn try_new(names: &[&str]) -> Result<Self, String> {
        // Interface names are at most 15 bytes: `t<pid>s<n>` fits for any pid.
        let tag = format!("t{}", std::process::id());
        let n = LABS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tag = format!("{tag}l{n}");
        let mut lab = Self {
            switch: format!("{tag}sw"),
            tag,
            hosts: Vec::new(),
            procs: Vec::new(),
        };
        ip(&["netns", "add", &lab.switch])?;
        ip(&["-n", &lab.switch, "link", "add", "br0", "type", "bridge"])?;
        ip(&["-n", &lab.switch, "link", "set", "br0", "up"])?;
        for (i, name) in names.iter().enumerate() {
            let host = Host {
                name: name.to_string(),
                netns: format!("{}h{i}", lab.tag),
                addr: format!("{SUBNET}.{}", i + 1),
                veth: format!("{}v{i}", lab.tag),
            };
            let peer = format!("{}p{i}", lab.tag);
            ip(&["netns", "add", &host.netns])?;
            lab.hosts.push(host);
            let host = lab.hosts.last().expect("just pushed");
            ip(&[
                "link", "add", &host.veth, "type", "veth", "peer", "name", &peer,
            ])?;
            ip(&["link", "set", &host.veth, "netns", &host.netns])?;
            ip(&["link", "set", &peer, "netns", &lab.switch])?;
            ip(&["-n", &lab.switch, "link", "set", &peer, "master", "br0"])?;
            ip(&["-n", &lab.switch, "link", "set", &peer, "up"])?;
            let cidr = format!("{}/24", host.addr);
            ip(&["-n", &host.netns, "addr", "add", &cidr, "dev", &host.veth])?;
            ip(&["-n", &host.netns, "link", "set", "lo", "up"])?;
            ip(&["-n", &host.netns, "link", "set", &host.veth, "up"])?;
        }
        Ok(lab)
    }

    /// The host named `name`.
    pub fn host(&self, name: &str) -> &Host {
        self.hosts
            .iter()
            .find(|h| h.name == name)
            .unwrap_or_else(|| panic!("no host {name} in the lab"))
    }

    /// A `temper` command that runs in `host`'s network namespace, sharing this machine's
    /// files (the orchestrator's host: the test reads its output folder).
    pub fn temper_on(&self, host: &str) -> Command {
        let h = self.host(host);
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &h.netns, env!("CARGO_BIN_EXE_temper")]);
        cmd
    }

    /// A `temper` command that runs on `host` as on a machine of its own: its own network
    /// namespace and a private mount namespace with empty tmpfs over `/tmp` and `/dev/shm`.
    /// The binary is bind-mounted at `/mnt` first (it may live under `/tmp`), so the agent's
    /// children start from `/mnt/temper`; `share`, if given, is bind-mounted at `/srv` (files
    /// a lab copies onto each host, such as its credentials). Everything the command starts
    /// dies with it (`unshare --kill-child`).
    pub fn temper_isolated_on(&self, host: &str, share: Option<&Path>) -> Command {
        let h = self.host(host);
        let bin = Path::new(env!("CARGO_BIN_EXE_temper"));
        let dir = bin.parent().expect("the binary has a folder");
        let share = share.map_or(String::new(), |s| {
            format!("mount --bind '{}' /srv && ", s.display())
        });
        let script = format!(
            "mount --bind '{}' /mnt && {share}mount -t tmpfs -o mode=1777 tmpfs /tmp && \
             mount -t tmpfs -o mode=1777 tmpfs /dev/shm && exec /mnt/{} \"$@\"",
            dir.display(),
            bin.file_name().expect("a file name").to_string_lossy()
        );
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &h.netns])
            .args(["unshare", "--mount", "--fork", "--kill-child"])
            .args(["sh", "-c", &script, "temper"]);
        cmd
    }

    /// Starts `cmd` as one of the lab's processes (killed with its group on drop), its
    /// stdout discarded.
    pub fn spawn(&mut self, mut cmd: Command, stderr: Stdio) -> usize {
        cmd.stdout(Stdio::null());
        self.spawn_keeping_stdout(cmd, stderr)
    }

    /// [`Lab::spawn`], with the stdout `cmd` was given.
    pub fn spawn_keeping_stdout(&mut self, mut cmd: Command, stderr: Stdio) -> usize {
        cmd.stderr(stderr);
        self.procs.push(Guard::spawn(cmd));
        self.procs.len() - 1
    }

    /// The lab's process `i`.
    pub fn proc(&mut self, i: usize) -> &mut Guard {
        &mut self.procs[i]
    }

    /// Whether process `pid` runs in `host`'s network namespace (its `ns/net` is the netns
    /// file `ip netns add` made).
    pub fn runs_on(&self, pid: u32, host: &str) -> bool {
        use std::os::unix::fs::MetadataExt;
        let ns = |p: String| std::fs::metadata(p).map(|m| (m.dev(), m.ino())).ok();
        let want = ns(format!("/run/netns/{}", self.host(host).netns));
        want.is_some() && ns(format!("/proc/{pid}/ns/net")) == want
    }

    /// Cuts `host` off the switch (a pulled cable).
    pub fn partition(&self, host: &str) {
        let h = self.host(host);
        ip(&["-n", &h.netns, "link", "set", &h.veth, "down"]).unwrap();
    }

    /// Plugs `host` back in.
    pub fn heal(&self, host: &str) {
        let h = self.host(host);
        ip(&["-n", &h.netns, "link", "set", &h.veth, "up"]).unwrap();
    }

    /// The lab's namespaces still on this machine.
    pub fn namespaces_left(&self) -> Vec<String> {
        let out = Command::new("ip").args(["netns", "list"]).output().unwrap();
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.split_whitespace().next())
            .filter(|n| n.starts_with(&self.tag))
            .map(str::to_string)
            .collect()
    }
}

static LABS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

impl Drop for Lab {
    fn drop(&mut self) {
        // The processes first (their groups: `ip netns exec` and `unshare` and what they
        // started), then the namespaces, which takes their veths with them.
        for p in &mut self.procs {
            p.signal_group(libc::SIGKILL);
            let _ = p.child.wait();
        }
        for h in &self.hosts {
            let _ = ip(&["netns", "del", &h.netns]);
        }
        let _ = ip(&["netns", "del", &self.switch]);
    }
}
