// Undo and redo over snapshots of the puppet's state (its pose and the keyframes).
// Every change ends with commit(): the state before it becomes one undo step, so a
// drag or a slider's whole move (its "change" event) is one step, however many
// frames it took.
export class History {
  constructor(take, restore, limit = 200) {
    this.take = take; this.restore = restore; this.limit = limit;
    this.undos = []; this.redos = [];
    this.committed = take();
    this.onChange = () => {};
  }
  commit() {
    const now = this.take();
    if (JSON.stringify(now) === JSON.stringify(this.committed)) return false;
    this.undos.push(this.committed);
    if (this.undos.length > this.limit) this.undos.shift();
    this.redos = [];
    this.committed = now;
    this.onChange();
    return true;
  }
  step(from, to) {
    this.commit();  // a change not yet committed is kept as a step, not lost
    if (!from.length) return false;
    to.push(this.committed);
    this.committed = from.pop();
    this.restore(structuredClone(this.committed));
    this.onChange();
    return true;
  }
  undo() { return this.step(this.undos, this.redos); }
  redo() { return this.step(this.redos, this.undos); }
}
