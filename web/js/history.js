// Undo and redo of the map (obstacles, bounds, start, goal, time budget) as JSON snapshots.

export class History {
  constructor(limit = 200) {
    this.limit = limit;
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
    if (this.states.length > this.limit) this.states.shift();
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
