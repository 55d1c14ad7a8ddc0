// Fetches each scan's binary points exactly once, a few at a time, retrying on
// network errors. A reset (server restart) bumps the generation so that answers to
// requests made before it are dropped instead of landing in the new map.

export class PointLoader {
  /**
   * @param {object} opts
   * @param {(index:number)=>Promise<Float32Array>} opts.fetchPoints
   * @param {(index:number, xyz:Float32Array)=>void} opts.onPoints
   * @param {(index:number, err:Error)=>void} [opts.onError]
   * @param {number} [opts.concurrency]
   * @param {number} [opts.maxAttempts]
   */
  constructor({ fetchPoints, onPoints, onError, concurrency = 4, maxAttempts = 6, retryMs = 300 }) {
    this.fetchPoints = fetchPoints;
    this.onPoints = onPoints;
    this.onError = onError ?? ((i, e) => console.warn(`rescuemap: scan ${i} points:`, e));
    this.concurrency = concurrency;
    this.maxAttempts = maxAttempts;
    this.retryMs = retryMs;
    this.queue = [];
    this.requested = new Set(); // queued, in flight or done: never fetched twice
    this.active = 0;
    this.generation = 0;
    this.failed = new Set();
  }

  enqueue(index) {
    if (this.requested.has(index)) return false;
    this.requested.add(index);
    this.queue.push({ index, attempt: 0 });
    this.pump();
    return true;
  }

  reset() {
    this.generation++;
    this.queue = [];
    this.requested.clear();
    this.failed.clear();
    this.active = 0;
  }

  get pending() {
    return this.queue.length + this.active;
  }

  pump() {
    while (this.active < this.concurrency && this.queue.length) {
      const job = this.queue.shift();
      this.run(job, this.generation);
    }
  }

  async run(job, gen) {
    this.active++;
    try {
      const xyz = await this.fetchPoints(job.index);
      if (gen !== this.generation) return;
      this.onPoints(job.index, xyz);
    } catch (err) {
      if (gen !== this.generation) return;
      job.attempt++;
      if (job.attempt < this.maxAttempts && !(err && err.status === 404) && !(err && err.status === 401)) {
        setTimeout(() => {
          if (gen !== this.generation) return;
          this.queue.push(job);
          this.pump();
        }, this.retryMs * 2 ** (job.attempt - 1));
      } else {
        this.failed.add(job.index);
        this.onError(job.index, err);
      }
    } finally {
      if (gen === this.generation) {
        this.active--;
        this.pump();
      }
    }
  }
}
