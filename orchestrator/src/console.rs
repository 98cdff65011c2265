//! `println!` and `eprintln!` that a closed terminal or pipe does not panic. `kennel run | head`
//! closes kennel's output after one line; a panic there (exit 101) would leave a run's nodes
//! unreaped and its recording unfinished, so the run goes on and its output is dropped.

/// `println!`, ignoring a failed write.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// `print!`, ignoring a failed write.
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}

/// `eprintln!`, ignoring a failed write.
macro_rules! errln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
