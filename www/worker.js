// Long runs off the main thread: regret curves and multi-run learning curves.
// Cancelling terminates the worker; the page starts a fresh one.
import init, { regret, learningCurve } from '../pkg/eppo.js';

const ready = init();

self.onmessage = async ({ data }) => {
  await ready;
  try {
    if (data.job === 'regret') {
      const total = data.requests.length * data.requests[0].runs;
      let before = 0;
      for (const req of data.requests) {
        const t0 = performance.now();
        const curve = regret(req, (done) => {
          if (done % 20 === 0 || done === req.runs) self.postMessage({ type: 'progress', done: before + done, total });
          return true;
        });
        before += req.runs;
        self.postMessage({ type: 'curve', alpha: req.alpha, mean: curve.mean, ci95: curve.ci95, ms: performance.now() - t0 });
      }
    } else if (data.job === 'learning') {
      const curve = learningCurve(data.spec, (done) => {
        self.postMessage({ type: 'progress', done, total: data.spec.runs });
        return true;
      });
      self.postMessage({ type: 'learning', mean: curve.mean_average_reward, ci95: curve.ci95 });
    }
    self.postMessage({ type: 'done' });
  } catch (e) {
    self.postMessage({ type: 'error', message: e?.message ?? String(e) });
  }
};
