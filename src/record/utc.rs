//! UTC calendar formatting of Unix time, for recording file names and metadata. Pure
//! arithmetic (proleptic Gregorian calendar, days-from-civil inverse), no clock access.

/// A UTC calendar date and time of day.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Utc {
    pub year: u64,
    pub month: u64,
    pub day: u64,
    pub hour: u64,
    pub minute: u64,
    pub second: u64,
    pub nanos: u64,
}

impl Utc {
    /// From nanoseconds since 1970-01-01T00:00:00Z.
    pub fn from_unix_ns(ns: u64) -> Self {
        let secs = ns / 1_000_000_000;
        let nanos = ns % 1_000_000_000;
        let days = secs / 86_400;
        let tod = secs % 86_400;
        // Shift the epoch to 0000-03-01 so leap days fall at the end of a 400-year era.
        let z = days + 719_468;
        let era = z / 146_097;
        let doe = z - era * 146_097;
        let yoe = (doe - doe / 1_460 + doe / 36_524 - doe / 146_096) / 365;
        let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
        let mp = (5 * doy + 2) / 153;
        let day = doy - (153 * mp + 2) / 5 + 1;
        let month = if mp < 10 { mp + 3 } else { mp - 9 };
        let year = yoe + era * 400 + u64::from(month <= 2);
        Self {
            year,
            month,
            day,
            hour: tod / 3_600,
            minute: tod % 3_600 / 60,
            second: tod % 60,
            nanos,
        }
    }

    /// `YYYYMMDDTHHMMSSZ`, the file-name form.
    pub fn compact(&self) -> String {
        format!(
            "{:04}{:02}{:02}T{:02}{:02}{:02}Z",
            self.year, self.month, self.day, self.hour, self.minute, self.second
        )
    }

    /// `YYYY-MM-DDTHH:MM:SS.nnnnnnnnnZ` (RFC 3339).
    pub fn rfc3339(&self) -> String {
        format!(
            "{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:09}Z",
            self.year, self.month, self.day, self.hour, self.minute, self.second, self.nanos
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn compact(secs: u64) -> String {
        Utc::from_unix_ns(secs * 1_000_000_000).compact()
    }

    #[test]
    fn known_instants() {
        assert_eq!(compact(0), "19700101T000000Z");
        // 1 700 000 000 s is 2023-11-14 22:13:20 UTC.
        assert_eq!(compact(1_700_000_000), "20231114T221320Z");
        // 2000-02-29 (a leap day of a century leap year) = 11 016 days after the epoch.
        assert_eq!(compact(11_016 * 86_400), "20000229T000000Z");
        // 2100-01-01 = 4 102 444 800 s; 2100 is not a leap year, so 2100-03-01 is 59 days on.
        assert_eq!(compact(4_102_444_800), "21000101T000000Z");
        assert_eq!(compact(4_102_444_800 + 59 * 86_400), "21000301T000000Z");
        // One second before midnight of 1999-12-31.
        assert_eq!(compact(946_684_799), "19991231T235959Z");
    }

    #[test]
    fn every_day_advances_by_one() {
        // Walk 1970…2200 day by day: the date must always be the successor of the previous.
        let mut prev = Utc::from_unix_ns(0);
        for d in 1..(230 * 366) {
            let cur = Utc::from_unix_ns(d * 86_400 * 1_000_000_000);
            let y = prev.year;
            let leap = (y.is_multiple_of(4) && !y.is_multiple_of(100)) || y.is_multiple_of(400);
            let len = match prev.month {
                2 if leap => 29,
                2 => 28,
                4 | 6 | 9 | 11 => 30,
                _ => 31,
            };
            let expect = if prev.day < len {
                (prev.year, prev.month, prev.day + 1)
            } else if prev.month < 12 {
                (prev.year, prev.month + 1, 1)
            } else {
                (prev.year + 1, 1, 1)
            };
            assert_eq!((cur.year, cur.month, cur.day), expect, "day {d}");
            prev = cur;
        }
    }

    #[test]
    fn rfc3339_has_nanoseconds() {
        assert_eq!(
            Utc::from_unix_ns(1_700_000_000_000_000_042).rfc3339(),
            "2023-11-14T22:13:20.000000042Z"
        );
    }
}
