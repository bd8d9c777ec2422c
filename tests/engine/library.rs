//! The engine's operators, selection and loop, as properties and against gplearn's semantics.

use normfit::gp::eval::eval_row;
use normfit::gp::init::{Primitives, build_program};
use normfit::gp::operators::{
    crossover, hoist_mutation, point_mutation, random_subtree, subtree_mutation,
};
use normfit::gp::random::program_rng;
use normfit::gp::selection::tournament;
use normfit::gp::{
    Columns, Evaluator, Function, InitMethod, Metric, Node, Params, Program, SymbolicRegressor,
};
use proptest::prelude::*;

fn prims(n_features: usize, const_range: Option<(f64, f64)>) -> Primitives {
    Primitives {
        functions: Function::ALL.to_vec(),
        n_features,
        const_range,
        weighted: false,
    }
}

fn method(i: u8) -> InitMethod {
    [InitMethod::HalfAndHalf, InitMethod::Grow, InitMethod::Full][i as usize % 3]
}

/// Every node is a known function, a feature in range or a constant in range.
fn check_terminals(p: &Program, pr: &Primitives) {
    for n in p.nodes() {
        match *n {
            Node::Feature(j) => assert!((j as usize) < pr.n_features),
            Node::Const(c) => {
                let (lo, hi) = pr.const_range.expect("constants only with a range");
                assert!(c >= lo && c <= hi);
            }
            Node::Func(f) => assert!(pr.functions.contains(&f)),
            Node::Weighted(j, _) => assert!(pr.weighted && (j as usize) < pr.n_features),
        }
    }
    // Re-validating from the raw nodes checks the arity invariant independently.
    Program::new(p.nodes().to_vec()).unwrap();
    assert_eq!(Program::parse(&p.to_gplearn(None), None).unwrap(), *p);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn initial_programs_respect_init_depth(seed in any::<u64>(), lo in 0usize..4, extra in 0usize..4,
                                           m in 0u8..3, nf in 1usize..5, consts in any::<bool>()) {
        let pr = prims(nf, consts.then_some((-1.0, 1.0)));
        let hi = lo + extra;
        let mut rng = program_rng(seed, 0, 0);
        let p = build_program(&pr, (lo, hi), method(m), &mut rng);
        check_terminals(&p, &pr);
        prop_assert!(p.depth() <= hi.max(1));
        prop_assert!(matches!(p.nodes()[0], Node::Func(_)), "gplearn's root is a function");
        if method(m) == InitMethod::Full {
            prop_assert!(p.depth() >= lo.max(1));
        }
    }

    #[test]
    fn offspring_are_valid_and_bounded(seed in any::<u64>(), nf in 1usize..5, m in 0u8..3) {
        let pr = prims(nf, Some((-2.0, 3.0)));
        let mut rng = program_rng(seed, 1, 2);
        let a = build_program(&pr, (2, 6), method(m), &mut rng);
        let b = build_program(&pr, (2, 6), method(m), &mut rng);

        let c = crossover(&a, &b, &mut rng);
        check_terminals(&c, &pr);
        prop_assert!(c.depth() <= a.depth() + b.depth());
        prop_assert!(c.len() < a.len() + b.len());

        let s = subtree_mutation(&a, &pr, (2, 6), method(m), &mut rng);
        check_terminals(&s, &pr);
        prop_assert!(s.depth() <= a.depth() + 6);

        let h = hoist_mutation(&a, &mut rng);
        check_terminals(&h, &pr);
        prop_assert!(h.depth() <= a.depth() && h.len() <= a.len());

        let (pm, changed) = point_mutation(&a, &pr, 0.3, &mut rng);
        check_terminals(&pm, &pr);
        prop_assert_eq!(pm.len(), a.len());
        prop_assert_eq!(pm.depth(), a.depth());
        for (x, y) in a.nodes().iter().zip(pm.nodes()) {
            match (x, y) {
                (Node::Func(f), Node::Func(g)) => prop_assert_eq!(f.arity(), g.arity()),
                (Node::Func(_), _) | (_, Node::Func(_)) => prop_assert!(false, "kind changed"),
                _ => {}
            }
        }
        if !changed {
            prop_assert_eq!(&pm, &a);
        }
    }

    #[test]
    fn vectorized_evaluation_matches_the_tree(seed in any::<u64>(), rows in 1usize..1200) {
        let pr = prims(3, Some((-1.0, 1.0)));
        let mut rng = program_rng(seed, 9, 9);
        let p = build_program(&pr, (1, 7), InitMethod::HalfAndHalf, &mut rng);
        let cols: Vec<Vec<f64>> = (0..3)
            .map(|j| (0..rows).map(|i| ((i * 31 + j * 17) % 97) as f64 / 24.0 - 2.0).collect())
            .collect();
        let got = Evaluator::new().eval(&p, Columns::new(&cols, rows).unwrap());
        for i in 0..rows {
            let want = eval_row(&p, &[cols[0][i], cols[1][i], cols[2][i]]);
            prop_assert!(got[i].to_bits() == want.to_bits() || (got[i].is_nan() && want.is_nan()));
        }
    }
}

#[test]
fn subtree_selection_weights_functions_nine_to_one() {
    // add(mul(X0, X1), X2): 2 functions, 3 terminals: P(function) = 1.8 / 2.1.
    let p = Program::parse("add(mul(X0, X1), X2)", None).unwrap();
    let mut rng = program_rng(1, 0, 0);
    let trials = 200_000;
    let funcs = (0..trials)
        .filter(|_| matches!(p.nodes()[random_subtree(&p, &mut rng).0], Node::Func(_)))
        .count();
    let frac = funcs as f64 / trials as f64;
    let want = 1.8 / 2.1;
    // 5 standard deviations of a binomial proportion.
    let sd = (want * (1.0 - want) / trials as f64).sqrt();
    assert!((frac - want).abs() < 5.0 * sd, "{frac} vs {want}");
}

#[test]
fn tournament_picks_the_best_contender() {
    let fitness: Vec<f64> = (0..50).map(f64::from).collect();
    let mut rng = program_rng(3, 0, 0);
    // With one contender, selection is uniform; with 2000 the best is (almost surely) drawn.
    assert_eq!(tournament(&fitness, 2000, false, &mut rng), 0);
    assert_eq!(tournament(&fitness, 2000, true, &mut rng), 49);
    // Size 2, minimizing: P(pick i) = ((50 - i)^2 - (49 - i)^2) / 2500.
    let trials = 100_000;
    let zero = (0..trials)
        .filter(|_| tournament(&fitness, 2, false, &mut rng) == 0)
        .count() as f64
        / trials as f64;
    let want = 99.0 / 2500.0;
    assert!((zero - want).abs() < 5.0 * (want * (1.0 - want) / trials as f64).sqrt());
}

fn toy_data() -> (Vec<Vec<f64>>, Vec<f64>) {
    let n = 120;
    let x0: Vec<f64> = (0..n).map(|i| i as f64 / 10.0).collect();
    let x1: Vec<f64> = (0..n).map(|i| ((i * 7) % 13) as f64 / 4.0).collect();
    let y = x0.iter().zip(&x1).map(|(a, b)| a * b + 0.5 * a).collect();
    (vec![x0, x1], y)
}

fn small(seed: u64, generations: usize) -> Params {
    Params {
        population_size: 200,
        generations,
        random_state: Some(seed),
        ..Params::default()
    }
}

#[test]
fn same_seed_same_result_for_any_thread_count() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let run = |jobs: i64| {
        let mut r = SymbolicRegressor::new(Params {
            n_jobs: Some(jobs),
            ..small(11, 15)
        });
        r.fit(x, &y, None).unwrap();
        let log: Vec<_> = r
            .log()
            .iter()
            .map(|l| {
                (
                    l.avg_length,
                    l.avg_fitness,
                    l.best_fitness,
                    l.best_program.clone(),
                )
            })
            .collect();
        (r.program().unwrap().program.clone(), log)
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    // And a different seed gives a different run.
    let mut r = SymbolicRegressor::new(small(12, 15));
    r.fit(x, &y, None).unwrap();
    assert_ne!(r.log()[0].avg_fitness, one.1[0].1);
}

#[test]
fn warm_start_equals_one_longer_run() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let mut long = SymbolicRegressor::new(small(5, 12));
    long.fit(x, &y, None).unwrap();
    let mut warm = SymbolicRegressor::new(Params {
        warm_start: true,
        ..small(5, 7)
    });
    warm.fit(x, &y, None).unwrap();
    assert_eq!(warm.log().len(), 7);
    warm.params.generations = 12;
    warm.fit(x, &y, None).unwrap();
    assert_eq!(warm.log().len(), 12);
    let key = |r: &SymbolicRegressor| -> Vec<(f64, f64, String)> {
        r.log()
            .iter()
            .map(|l| (l.avg_fitness, l.best_fitness, l.best_program.clone()))
            .collect()
    };
    assert_eq!(key(&warm), key(&long));
    assert_eq!(warm.program().unwrap(), long.program().unwrap());
    // Fewer generations than already fitted is an error, as in gplearn.
    warm.params.generations = 3;
    assert!(warm.fit(x, &y, None).is_err());
}

#[test]
fn fit_finds_an_exact_formula_and_reports_consistent_figures() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let mut r = SymbolicRegressor::new(Params {
        population_size: 500,
        generations: 40,
        random_state: Some(1),
        function_set: vec![Function::Add, Function::Mul],
        const_range: Some((0.5, 0.5)),
        ..Params::default()
    });
    r.fit(x, &y, None).unwrap();
    let best = r.program().unwrap();
    let pred = Evaluator::new().eval(&best.program, x);
    let mut s = normfit::gp::fitness::Scratch::default();
    // The recorded raw fitness is what the program earns.
    assert_eq!(
        best.raw_fitness,
        Metric::MeanAbsoluteError.raw(&y, &pred, None, &mut s)
    );
    assert!(r.score(x, &y).unwrap() > 0.99, "{}", best.program);
    // The final program is the best raw fitness of the last generation.
    let last = r.population();
    assert!(last.iter().all(|i| i.raw_fitness >= best.raw_fitness));
    let l = r.log().last().unwrap();
    assert_eq!(l.best_fitness, best.raw_fitness);
    // Penalized fitness = raw + 0.001 * length for an error metric.
    for i in last {
        assert_eq!(i.fitness, i.raw_fitness + 0.001 * i.program.len() as f64);
    }
}

#[test]
fn stopping_criteria_ends_the_run_early() {
    let (cols, _) = toy_data();
    let y: Vec<f64> = cols[0].clone(); // y = X0 exactly
    let x = Columns::new(&cols, y.len()).unwrap();
    let mut r = SymbolicRegressor::new(Params {
        stopping_criteria: 1e-12,
        ..small(2, 50)
    });
    r.fit(x, &y, None).unwrap();
    assert!(r.log().len() < 50);
    assert!(r.program().unwrap().raw_fitness <= 1e-12);
}

#[test]
fn max_samples_records_out_of_bag_fitness() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let mut r = SymbolicRegressor::new(Params {
        max_samples: 0.6,
        ..small(4, 5)
    });
    r.fit(x, &y, None).unwrap();
    assert!(r.log().iter().all(|l| l.best_oob_fitness.is_some()));
    assert!(r.population().iter().all(|i| i.oob_fitness.is_some()));
    let mut full = SymbolicRegressor::new(small(4, 5));
    full.fit(x, &y, None).unwrap();
    assert!(full.log().iter().all(|l| l.best_oob_fitness.is_none()));
}

#[test]
fn auto_parsimony_and_every_metric_run() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    for metric in Metric::ALL {
        let mut r = SymbolicRegressor::new(Params {
            metric,
            parsimony_coefficient: normfit::gp::Parsimony::Auto,
            ..small(8, 4)
        });
        r.fit(x, &y, None).unwrap();
        let best = r.program().unwrap();
        assert!(best.raw_fitness.is_finite(), "{metric:?}");
        assert!(r.log().iter().all(|l| l.parsimony_coefficient.is_finite()));
    }
}

#[test]
fn pareto_front_is_non_dominated_and_leaves_the_run_unchanged() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let mut plain = SymbolicRegressor::new(small(9, 10));
    plain.fit(x, &y, None).unwrap();
    let mut front = SymbolicRegressor::new(Params {
        pareto: true,
        ..small(9, 10)
    });
    front.fit(x, &y, None).unwrap();
    // Recording the front draws nothing and changes nothing.
    assert_eq!(plain.program().unwrap(), front.program().unwrap());
    let f = front.front();
    assert!(f.len() >= 2);
    for w in f.windows(2) {
        assert!(w[0].program.len() < w[1].program.len());
        assert!(
            w[1].raw_fitness < w[0].raw_fitness,
            "dominated member in the front"
        );
    }
    // The front's best is at least as good as any program of the last generation.
    let best = f.last().unwrap().raw_fitness;
    assert!(front.population().iter().all(|i| i.raw_fitness >= best));
}

#[test]
fn constant_optimization_improves_fits_and_stays_deterministic() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let opt = Params {
        optimize_constants: Some(normfit::gp::ConstOpt {
            probability: 0.5,
            iterations: 10,
        }),
        metric: Metric::Mse,
        ..small(3, 8)
    };
    let run = |jobs| {
        let mut r = SymbolicRegressor::new(Params {
            n_jobs: Some(jobs),
            ..opt.clone()
        });
        r.fit(x, &y, None).unwrap();
        r.program().unwrap().clone()
    };
    let a = run(1);
    assert_eq!(a, run(2));
    let mut base = SymbolicRegressor::new(Params {
        metric: Metric::Mse,
        ..small(3, 8)
    });
    base.fit(x, &y, None).unwrap();
    assert!(a.raw_fitness <= base.program().unwrap().raw_fitness);
}

/// A creator that makes one fixed program.
struct Fixed(Program);

impl normfit::gp::init::Creator for Fixed {
    fn create(&self, _rng: &mut normfit::gp::random::Rng) -> Program {
        self.0.clone()
    }
}

/// A local search that counts the children it sees (in a counter the test shares) and leaves
/// them alone.
struct Count(std::sync::Arc<std::sync::atomic::AtomicUsize>);

impl normfit::gp::variation::OffspringStep for Count {
    fn apply(
        &self,
        _child: &mut Program,
        _problem: &normfit::gp::Problem<'_>,
        _rng: &mut normfit::gp::random::Rng,
    ) -> bool {
        self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        false
    }
}

/// A selector that always picks the first program.
struct First;

impl normfit::gp::selection::Selector for First {
    fn select(&self, _fitness: &[f64], _rng: &mut normfit::gp::random::Rng) -> usize {
        0
    }
}

#[test]
fn the_loop_runs_the_creator_and_local_search_it_is_given() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let fixed = Program::parse("mul(X0, X1)", None).unwrap();
    let count = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let (f, c) = (fixed.clone(), count.clone());
    let customize = move |s: &mut normfit::gp::Steps| {
        s.creator = Box::new(Fixed(f.clone()));
        s.local_search.push(Box::new(Count(c.clone())));
    };
    let hooks = normfit::gp::Hooks {
        steps: Some(&customize),
        ..Default::default()
    };
    let mut r = SymbolicRegressor::new(small(3, 1));
    let problem = normfit::gp::Problem::new(x, &y, None).unwrap();
    r.fit_problem(&problem, hooks).unwrap();
    assert!(r.population().iter().all(|i| i.program == fixed));
    assert_eq!(r.log()[0].best_program, "mul(X0, X1)");
    // One generation of 200: the local search saw every child once.
    assert_eq!(count.load(std::sync::atomic::Ordering::Relaxed), 200);
}

#[test]
fn a_selector_replaces_gplearns_tournament_and_the_default_steps_change_nothing() {
    use normfit::gp::Lineage;
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let problem = normfit::gp::Problem::new(x, &y, None).unwrap();
    let params = Params {
        p_crossover: 1.0,
        p_subtree_mutation: 0.0,
        p_hoist_mutation: 0.0,
        p_point_mutation: 0.0,
        ..small(5, 3)
    };
    let run = |hooks: normfit::gp::Hooks<'_>| {
        let mut r = SymbolicRegressor::new(params.clone());
        r.fit_problem(&problem, hooks).unwrap();
        r
    };
    let p = params.clone();
    let first = move |s: &mut normfit::gp::Steps| {
        s.variation = Box::new(normfit::gp::variation::GplearnVariation::with_selector(
            &p,
            s.primitives.clone(),
            Box::new(First),
        ));
    };
    let r = run(normfit::gp::Hooks {
        steps: Some(&first),
        ..Default::default()
    });
    for ind in r.population() {
        match &ind.lineage {
            Some(Lineage::Crossover { parent, donor, .. }) => assert_eq!((*parent, *donor), (0, 0)),
            other => panic!("every child is a crossover of program 0: {other:?}"),
        }
    }
    // The steps built from the parameters, passed through a hook, are gplearn's run unchanged;
    // the tournament picks parents other than the first.
    let plain = run(Default::default());
    let same = run(normfit::gp::Hooks {
        steps: Some(&|_: &mut normfit::gp::Steps| {}),
        ..Default::default()
    });
    assert_eq!(
        plain.program().unwrap().program,
        same.program().unwrap().program
    );
    assert_eq!(plain.log().len(), same.log().len());
    assert!(plain.population().iter().any(|i| matches!(
        &i.lineage,
        Some(Lineage::Crossover { parent, .. }) if *parent != 0
    )));
}

#[test]
fn a_custom_evaluator_scores_the_front_and_the_polish_as_it_scores_the_generations() {
    let (cols, y) = toy_data();
    let x = Columns::new(&cols, y.len()).unwrap();
    let problem = normfit::gp::Problem::new(x, &y, None).unwrap();
    let params = Params {
        pareto: true,
        polish: Some(normfit::gp::Polish::default()),
        ..small(4, 3)
    };
    // The parameters say mean absolute error; the evaluator the hook gives says mse.
    let mse = |s: &mut normfit::gp::Steps| {
        s.evaluator.metric = normfit::gp::Metric::Mse;
    };
    let mut r = SymbolicRegressor::new(params);
    r.fit_problem(
        &problem,
        normfit::gp::Hooks {
            steps: Some(&mse),
            ..Default::default()
        },
    )
    .unwrap();
    let mse_of = |p: &Program| {
        let pred = normfit::gp::Evaluator::new().eval(p, x);
        pred.iter()
            .zip(&y)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / y.len() as f64
    };
    let front = r.front();
    assert!(!front.is_empty());
    for e in front {
        let want = mse_of(&e.program);
        assert!(
            (e.raw_fitness - want).abs() <= 1e-12 * want.max(1e-300),
            "front: {} vs mse {want}",
            e.raw_fitness
        );
    }
    let best = r.program().unwrap();
    let want = mse_of(&best.program);
    assert!(
        (best.raw_fitness - want).abs() <= 1e-12 * want.max(1e-300),
        "result: {} vs mse {want}",
        best.raw_fitness
    );
}
