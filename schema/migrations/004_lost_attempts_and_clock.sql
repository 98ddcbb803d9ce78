-- Granary schema version 4: lost workers counted apart from failures, and the clock reference
-- that lets the queue notice a wall-clock step. Only adds to tables of schema version 1, so it
-- applies after any version 3.

-- An attempt whose lease expired (its worker was killed, starved or cut off) is not the job's
-- fault: it counts here, against the queue's own, larger limit (QueueConfig::max_lost_attempts),
-- not in failures. Reset, like failures, by a user's retry.
ALTER TABLE jobs ADD COLUMN lost_attempts INTEGER NOT NULL DEFAULT 0;

-- One row: a reading of the wall and monotonic clocks of this machine, taken together. When
-- the wall clock has since moved by more than the monotonic one (a clock step), the next queue
-- transaction shifts every lease and back-off by the step and takes a new reading, so no lease
-- expires or outlives its length because of it. boot_id tells a monotonic clock restarted by a
-- reboot (a new reading, nothing shifted). jobs.failures now counts failed attempts only.
CREATE TABLE queue_clock (
    id          INTEGER PRIMARY KEY CHECK (id = 1),
    wall_s      REAL NOT NULL,
    monotonic_s REAL NOT NULL,
    boot_id     TEXT NOT NULL
);
