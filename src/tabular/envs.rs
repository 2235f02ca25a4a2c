//! The paper's three environments (Figure 4, Appendix B) and the grid builder
//! behind two of them, which also builds user-edited grids.
//!
//! Episodes end by restart: a transition that ends an episode yields its
//! reward and lands in the start state. Cells that end episodes (holes, cliff,
//! goal) and walls keep their place in the state indexing but are never
//! occupied; their rows lead to the start with reward 0.
//!
//! Public: [`EnvName`] and its [`Preset`] (what the CLI and the page offer),
//! the [`chain`] and [`Grid`] builders, and the [`Cell`]s of a grid.

use crate::core::error::{check_range, printable, Error, MdpReason};
use crate::tabular::mdp::{Mdp, Outcome};
use serde::{Deserialize, Serialize};

/// A named environment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EnvName {
    /// gym's NChain, 8 states × 2 actions ([`chain`], Appendix B, Table "Chain").
    Chain,
    /// gymnasium's CliffWalking, 4 × 12 cells × 4 actions ([`Grid::cliffwalking`]).
    Cliffwalking,
    /// gymnasium's FrozenLake 4 × 4, slippery ([`Grid::frozenlake`]).
    Frozenlake,
}

impl EnvName {
    /// The three environments of Figure 4, in its row order.
    pub const ALL: [EnvName; 3] = [EnvName::Chain, EnvName::Cliffwalking, EnvName::Frozenlake];

    /// The environment called `s` (`chain`, `cliffwalking` or `frozenlake`).
    ///
    /// # Errors
    /// An unknown name ([`Error::UnknownName`], the name escaped so that a
    /// newline cannot split the message).
    pub fn parse(s: &str) -> Result<EnvName, Error> {
        match s {
            "chain" => Ok(EnvName::Chain),
            "cliffwalking" => Ok(EnvName::Cliffwalking),
            "frozenlake" => Ok(EnvName::Frozenlake),
            _ => Err(Error::UnknownName {
                kind: "environment",
                name: printable(s),
                expected: "chain, cliffwalking or frozenlake",
            }),
        }
    }

    /// The lowercase name [`EnvName::parse`] accepts.
    pub fn as_str(self) -> &'static str {
        match self {
            EnvName::Chain => "chain",
            EnvName::Cliffwalking => "cliffwalking",
            EnvName::Frozenlake => "frozenlake",
        }
    }

    /// The environment with the paper's parameters.
    pub fn build(self) -> Mdp {
        match self {
            EnvName::Chain => chain(&ChainParams::default()),
            EnvName::Cliffwalking => Grid::cliffwalking().build(),
            EnvName::Frozenlake => Grid::frozenlake().build(),
        }
        // Display, not Debug: the panic path keeps the error's Debug out of the wasm.
        .unwrap_or_else(|e| panic!("the default environments are valid: {e}"))
    }

    /// The grid behind the environment (`None` for the chain).
    pub fn grid(self) -> Option<Grid> {
        match self {
            EnvName::Chain => None,
            EnvName::Cliffwalking => Some(Grid::cliffwalking()),
            EnvName::Frozenlake => Some(Grid::frozenlake()),
        }
    }
}

/// gym's NChain: states in a row, start 0; action 0 moves forward (reward 0,
/// or `large` for staying at the end), action 1 returns to 0 with `small`;
/// the chosen action happens with probability `success`, the other otherwise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ChainParams {
    /// Number of states n in the row (the paper: 8).
    pub states: usize,
    /// Probability that the chosen action happens (the paper: 0.9).
    pub success: f64,
    /// Reward for returning to state 0 (the paper: 2).
    pub small: f64,
    /// Reward for moving forward in the last state n − 1 (the paper: 10).
    pub large: f64,
}

impl Default for ChainParams {
    fn default() -> Self {
        ChainParams {
            states: 8,
            success: 0.9,
            small: 2.0,
            large: 10.0,
        }
    }
}

/// Builds the chain.
///
/// # Errors
/// `states` outside [2, 256], `success` outside [0, 1], non-finite rewards.
pub fn chain(p: &ChainParams) -> Result<Mdp, Error> {
    if !(2..=256).contains(&p.states) {
        return Err(Error::Parameter {
            name: "states",
            value: p.states as f64,
            allowed: "an integer in [2, 256]",
        });
    }
    check_range("success", p.success, 0.0, 1.0, "in [0, 1]")?;
    check_range("small", p.small, -1e6, 1e6, "finite, |small| ≤ 1e6")?;
    check_range("large", p.large, -1e6, 1e6, "finite, |large| ≤ 1e6")?;
    let n = p.states;
    let forward = |s: usize| {
        if s + 1 < n {
            (s + 1, 0.0)
        } else {
            (s, p.large)
        }
    };
    let back = (0, p.small);
    let rows = (0..n)
        .map(|s| {
            let f = forward(s);
            [(f, back), (back, f)]
                .iter()
                .map(|&(chosen, other)| {
                    merge(vec![
                        Outcome {
                            p: p.success,
                            next: chosen.0,
                            reward: chosen.1,
                        },
                        Outcome {
                            p: 1.0 - p.success,
                            next: other.0,
                            reward: other.1,
                        },
                    ])
                })
                .collect()
        })
        .collect();
    Mdp::new(0, rows)
}

/// What a grid cell is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// `S`: where every episode starts (exactly one).
    Start,
    /// `F` or `.`: entering it yields the step reward.
    Free,
    /// `#` or `W`: moves into it stay put; never occupied.
    Wall,
    /// `H`: ends the episode (FrozenLake).
    Hole,
    /// `C`: ends the episode (CliffWalking).
    Cliff,
    /// `G`: ends the episode with the goal reward.
    Goal,
}

impl Cell {
    fn parse(c: char) -> Option<Cell> {
        Some(match c {
            'S' => Cell::Start,
            'F' | '.' => Cell::Free,
            '#' | 'W' => Cell::Wall,
            'H' => Cell::Hole,
            'C' => Cell::Cliff,
            'G' => Cell::Goal,
            _ => return None,
        })
    }
    /// Whether entering the cell ends the episode.
    pub(crate) fn ends_episode(self) -> bool {
        matches!(self, Cell::Hole | Cell::Cliff | Cell::Goal)
    }
}

/// A grid world: a map of cells (`S` start, `F`/`.` free, `#` wall, `H` hole,
/// `C` cliff, `G` goal), four moves, and rewards for entering each kind of cell.
/// `rewards` overrides the reward for entering single cells: `(row·width + column, reward)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// The rows of the map, top first, one character per cell.
    pub map: Vec<String>,
    /// The moves `(row, column)` in action order.
    pub moves: [(i32, i32); 4],
    /// Probability of the intended move; the two perpendicular ones share the rest.
    pub success: f64,
    /// Reward for entering a free (or the start) cell, or bumping into an edge or a wall.
    pub step_reward: f64,
    /// Reward for entering a hole.
    pub hole_reward: f64,
    /// Reward for entering the cliff.
    pub cliff_reward: f64,
    /// Reward for entering the goal.
    pub goal_reward: f64,
    /// Per-cell overrides of the entering reward, `(row·width + column, reward)`.
    #[serde(default)]
    pub rewards: Vec<(usize, f64)>,
}

const UP: (i32, i32) = (-1, 0);
const DOWN: (i32, i32) = (1, 0);
const LEFT: (i32, i32) = (0, -1);
const RIGHT: (i32, i32) = (0, 1);

impl Grid {
    /// gymnasium's CliffWalking: 4×12, start (3,0), goal (3,11), cliff between;
    /// actions up, right, down, left; −1 a step, −10 into the cliff, +100 at the goal.
    pub fn cliffwalking() -> Grid {
        let mut map = vec!["F".repeat(12); 3];
        map.push(format!("S{}G", "C".repeat(10)));
        Grid {
            map,
            moves: [UP, RIGHT, DOWN, LEFT],
            success: 1.0,
            step_reward: -1.0,
            hole_reward: -10.0,
            cliff_reward: -10.0,
            goal_reward: 100.0,
            rewards: Vec::new(),
        }
    }

    /// gymnasium's FrozenLake 4×4 (`SFFF/FHFH/FFFH/HFFG`): actions left, down,
    /// right, up; the intended move with probability 0.8, each perpendicular 0.1;
    /// +1 on entering G.
    pub fn frozenlake() -> Grid {
        Grid {
            map: ["SFFF", "FHFH", "FFFH", "HFFG"].map(String::from).to_vec(),
            moves: [LEFT, DOWN, RIGHT, UP],
            success: 0.8,
            step_reward: 0.0,
            hole_reward: 0.0,
            cliff_reward: 0.0,
            goal_reward: 1.0,
            rewards: Vec::new(),
        }
    }

    /// Number of rows.
    pub fn height(&self) -> usize {
        self.map.len()
    }
    /// Number of columns (of row 0; [`Grid::cells`] checks the others).
    pub fn width(&self) -> usize {
        self.map.first().map_or(0, |r| r.chars().count())
    }

    /// The cells, row-major.
    ///
    /// # Errors
    /// An empty or ragged map, an unknown character, or not exactly one start.
    pub fn cells(&self) -> Result<Vec<Cell>, Error> {
        let w = self.width();
        if self.map.is_empty() || w == 0 {
            return Err(Error::Mdp(MdpReason::EmptyMap));
        }
        let mut cells = Vec::with_capacity(w * self.height());
        for (r, row) in self.map.iter().enumerate() {
            if row.chars().count() != w {
                return Err(Error::Mdp(MdpReason::RaggedMap {
                    row: r,
                    cells: row.chars().count(),
                    width: w,
                }));
            }
            for (c, ch) in row.chars().enumerate() {
                cells.push(Cell::parse(ch).ok_or(Error::Mdp(MdpReason::UnknownCell {
                    row: r,
                    column: c,
                    cell: ch,
                }))?);
            }
        }
        let starts = cells.iter().filter(|&&c| c == Cell::Start).count();
        if starts != 1 {
            return Err(Error::Mdp(MdpReason::Starts(starts)));
        }
        Ok(cells)
    }

    /// Builds the MDP: state index = row·width + column.
    ///
    /// # Errors
    /// As [`Grid::cells`]; `success` outside [0, 1]; non-finite rewards; a
    /// `rewards` list of the wrong length.
    pub fn build(&self) -> Result<Mdp, Error> {
        let cells = self.cells()?;
        check_range("success", self.success, 0.0, 1.0, "in [0, 1]")?;
        for (name, v) in [
            ("step_reward", self.step_reward),
            ("hole_reward", self.hole_reward),
            ("cliff_reward", self.cliff_reward),
            ("goal_reward", self.goal_reward),
        ] {
            check_range(name, v, -1e6, 1e6, "finite, |reward| ≤ 1e6")?;
        }
        let mut entering_override = vec![None; cells.len()];
        for &(i, r) in &self.rewards {
            if i >= cells.len() {
                return Err(Error::Mdp(MdpReason::RewardCell {
                    cell: i,
                    cells: cells.len(),
                }));
            }
            check_range("reward", r, -1e6, 1e6, "finite, |reward| ≤ 1e6")?;
            entering_override[i] = Some(r);
        }
        let (h, w) = (self.height() as i32, self.width() as i32);
        let start = cells
            .iter()
            .position(|&c| c == Cell::Start)
            .expect("checked");
        let entering = |i: usize| -> f64 {
            if let Some(r) = entering_override[i] {
                return r;
            }
            match cells[i] {
                Cell::Hole => self.hole_reward,
                Cell::Cliff => self.cliff_reward,
                Cell::Goal => self.goal_reward,
                _ => self.step_reward,
            }
        };
        let target = |s: usize, m: (i32, i32)| -> Outcome {
            let (r, c) = (s as i32 / w + m.0, s as i32 % w + m.1);
            let t = if r < 0
                || r >= h
                || c < 0
                || c >= w
                || cells[(r * w + c) as usize] == Cell::Wall
            {
                s
            } else {
                (r * w + c) as usize
            };
            let next = if cells[t].ends_episode() { start } else { t };
            Outcome {
                p: 0.0,
                next,
                reward: entering(t),
            }
        };
        let side = (1.0 - self.success) / 2.0;
        let rows = (0..cells.len())
            .map(|s| {
                (0..4)
                    .map(|a| {
                        if cells[s].ends_episode() || cells[s] == Cell::Wall {
                            return vec![Outcome {
                                p: 1.0,
                                next: start,
                                reward: 0.0,
                            }];
                        }
                        let m = self.moves[a];
                        let perp = [(m.1, m.0), (-m.1, -m.0)];
                        let mut outs = vec![Outcome {
                            p: self.success,
                            ..target(s, m)
                        }];
                        for q in perp {
                            outs.push(Outcome {
                                p: side,
                                ..target(s, q)
                            });
                        }
                        merge(outs)
                    })
                    .collect()
            })
            .collect();
        Mdp::new(start, rows)
    }
}

/// Drops zero-probability outcomes and merges those with the same next state
/// and reward.
#[allow(clippy::float_cmp)] // only bit-identical rewards merge
fn merge(outs: Vec<Outcome>) -> Vec<Outcome> {
    let mut merged: Vec<Outcome> = Vec::with_capacity(outs.len());
    for o in outs.into_iter().filter(|o| o.p > 0.0) {
        match merged
            .iter_mut()
            .find(|m| m.next == o.next && m.reward == o.reward)
        {
            Some(m) => m.p += o.p,
            None => merged.push(o),
        }
    }
    merged
}

/// The paper's Appendix B settings for an environment: the temperature
/// schedule `η_i = η₀ aⁱ` (i = 0, 1, …) and the sizes of Figure 4's runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Preset {
    /// Transitions sampled per policy update.
    pub samples: usize,
    /// Policy-iteration steps.
    pub iterations: usize,
    /// Initial temperature η₀.
    pub eta0: f64,
    /// Decay `a` of the schedule.
    pub decay: f64,
    /// Independent runs averaged.
    pub runs: usize,
}

impl EnvName {
    /// The environment's Appendix B table (chain: 800 samples, 30 iterations,
    /// (η₀, a) = (15, 0.9); cliffwalking: 1500, 40, (50, 0.9); frozenlake:
    /// 2000, 50, (1, 0.8); 10 runs each).
    pub fn preset(self) -> Preset {
        match self {
            EnvName::Chain => Preset {
                samples: 800,
                iterations: 30,
                eta0: 15.0,
                decay: 0.9,
                runs: 10,
            },
            EnvName::Cliffwalking => Preset {
                samples: 1500,
                iterations: 40,
                eta0: 50.0,
                decay: 0.9,
                runs: 10,
            },
            EnvName::Frozenlake => Preset {
                samples: 2000,
                iterations: 50,
                eta0: 1.0,
                decay: 0.8,
                runs: 10,
            },
        }
    }
}
