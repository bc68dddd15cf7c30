// Undo and redo of the map (obstacles, bounds, start, goal, time budget) as JSON snapshots.
// A snapshot of a map with a large occupancy grid is megabytes (4 million cells are 5.3 MB of
// base64), so the history also keeps to a budget of characters: the oldest steps go first.

export class History {
  constructor(limit = 200, maxChars = 100e6) {
    this.limit = limit;
    this.maxChars = maxChars;
    this.states = [];
    this.index = -1;
  }

  reset(doc) {
    this.states = [JSON.stringify(doc)];
    this.index = 0;
  }

  /** Record doc as the newest state; returns false when nothing changed. */
  commit(doc) {
    const s = JSON.stringify(doc);
    if (s === this.states[this.index]) return false;
    this.states.length = this.index + 1;
    this.states.push(s);
    let chars = this.states.reduce((n, x) => n + x.length, 0);
    while (this.states.length > 1 && (this.states.length > this.limit || chars > this.maxChars)) chars -= this.states.shift().length;
    this.index = this.states.length - 1;
    return true;
  }

  canUndo() {
    return this.index > 0;
  }

  canRedo() {
    return this.index < this.states.length - 1;
  }

  undo() {
    if (!this.canUndo()) return null;
    this.index -= 1;
    return JSON.parse(this.states[this.index]);
  }

  redo() {
    if (!this.canRedo()) return null;
    this.index += 1;
    return JSON.parse(this.states[this.index]);
  }
}
