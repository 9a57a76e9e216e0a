// hybridpm's page script, added to viser's page by app/viser_hooks.py and allowed by its hash.
//
// 1. Typed boxes apply when the user is done.  viser sends a number or text box's value on
//    every keystroke, so a half-typed "1" of "1200" would be applied (or refused).  Here the
//    keystrokes of a box stay in the page until Enter, leaving the box, or a pause of
//    PAUSE_MS with a plain number; only then React (and so the server) sees the value.  A
//    number box holding anything but a plain decimal number ("1e308", "1,5") is not passed
//    on (the toolkit would strip it to "1308", "15"): the box says so and gets its old value
//    back when the user leaves it.
// 2. Keyboard shortcuts and the page's address reach the server through a hidden text box
//    (CHANNEL): arrows nudge the pose, Space toggles the demonstration, Escape stops motion.
// 3. "Copy link" copies the share link with the open mode and tab.
// 4. A row of tabs that would wrap onto a second row drops its icons and narrows its tabs,
//    so every mode and sub-tab stays on one row.
(() => {
  const PAUSE_MS = 1000;
  const CHANNEL = "hybridpm-channel";
  const SHARE_CODE = "Share code";
  const PLAIN_NUMBER = /^\s*[-+]?(\d+\.?\d*|\.\d+)\s*$/;
  const BOXES = ".mantine-NumberInput-input, .mantine-TextInput-input";
  const pending = new Map(); // box -> {timer, before}

  const rowOf = (label) => {
    for (const el of document.querySelectorAll("label")) {
      if (el.textContent === label) return el.closest(".mantine-Flex-root");
    }
    return null;
  };
  const channelBox = () => rowOf(CHANNEL)?.querySelector("input") ?? null;
  const isNumberBox = (box) => box.classList.contains("mantine-NumberInput-input");
  const typedBox = (target) =>
    target instanceof HTMLInputElement &&
    target.matches(BOXES) &&
    !target.disabled &&
    target !== channelBox();

  // React tracks the value it last rendered: a value set through the element's own setter
  // is not a change, one set through the prototype's is, and an input event then reports it.
  const nativeSet = Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, "value").set;
  const report = (box, value) => {
    nativeSet.call(box, value);
    box.dispatchEvent(new Event("input", { bubbles: true }));
  };

  const errorOf = (box) => box.parentElement?.querySelector(":scope > .hybridpm-error");
  const clearError = (box) => {
    errorOf(box)?.remove();
    box.removeAttribute("aria-invalid");
    box.style.removeProperty("border-color");
  };
  const showError = (box, text) => {
    clearError(box);
    const note = document.createElement("div");
    note.className = "hybridpm-error";
    note.setAttribute("role", "alert");
    note.style.cssText = "color:#c92a2a;font-size:0.75em;padding-top:0.15em";
    note.textContent = `"${text}" is not a number: use digits, one point and a sign`;
    box.parentElement.appendChild(note);
    box.setAttribute("aria-invalid", "true");
    box.style.setProperty("border-color", "#c92a2a");
  };

  const valid = (box) => !isNumberBox(box) || PLAIN_NUMBER.test(box.value);

  // Pass the typed value on (finished: the user pressed Enter or left the box).
  const commit = (box, finished) => {
    const entry = pending.get(box);
    if (entry === undefined) return;
    if (!valid(box)) {
      if (!finished) return;
      pending.delete(box);
      clearTimeout(entry.timer);
      showError(box, box.value);
      box.value = entry.before; // through React's setter: the old value, reported to nobody
      return;
    }
    pending.delete(box);
    clearTimeout(entry.timer);
    clearError(box);
    report(box, box.value);
  };

  window.addEventListener(
    "input",
    (event) => {
      const box = event.target;
      if (!event.isTrusted || !typedBox(box)) return;
      event.stopImmediatePropagation();
      let entry = pending.get(box);
      if (entry === undefined) {
        entry = { before: box.defaultValue, timer: 0 };
        // The value React rendered, before the first keystroke changed the element.
        entry.before = box.getAttribute("value") ?? box.defaultValue;
        pending.set(box, entry);
      }
      clearTimeout(entry.timer);
      if (isNumberBox(box) && valid(box)) clearError(box);
      entry.timer = setTimeout(() => commit(box, false), PAUSE_MS);
    },
    true,
  );
  // The browser's own change event on leaving the box would pass the value on unchecked.
  window.addEventListener(
    "change",
    (event) => {
      if (event.isTrusted && pending.has(event.target)) {
        event.stopImmediatePropagation();
        commit(event.target, true);
      }
    },
    true,
  );
  window.addEventListener("focusout", (event) => commit(event.target, true), true);
  window.addEventListener(
    "keydown",
    (event) => {
      if (pending.has(event.target)) {
        // Enter applies; arrows step from the typed value, not from the one before it.
        if (["Enter", "ArrowUp", "ArrowDown"].includes(event.key)) commit(event.target, true);
        return;
      }
      shortcut(event);
    },
    true,
  );

  // ------------------------------------------------------------------ the channel
  let sequence = 0;
  const counts = { nudge: [0, 0, 0, 0, 0, 0], space: 0, escape: 0 };
  const send = (extra) => {
    const box = channelBox();
    if (box === null) return false;
    sequence += 1;
    // Totals, not events: viser sends only the latest value of a box, so a message may
    // replace one the server never saw, and the server applies the difference.
    report(box, JSON.stringify({ seq: sequence, ...counts, ...extra }));
    return true;
  };

  const NUDGES = {
    // key: [axis without modifier, with Shift, with Ctrl/Cmd, sign]
    ArrowRight: [0, 5, 3, +1],
    ArrowLeft: [0, 5, 3, -1],
    ArrowUp: [1, 2, 4, +1],
    ArrowDown: [1, 2, 4, -1],
  };
  const interactive = (target) =>
    target instanceof Element &&
    target.closest("input, textarea, select, button, [role=slider], [contenteditable=true]");

  function shortcut(event) {
    if (event.altKey || interactive(event.target) || channelBox() === null) return;
    const nudge = NUDGES[event.key];
    if (nudge !== undefined) {
      const axis = event.shiftKey ? nudge[1] : event.ctrlKey || event.metaKey ? nudge[2] : nudge[0];
      counts.nudge[axis] += nudge[3];
    } else if (event.key === " " && !event.shiftKey && !event.ctrlKey && !event.metaKey) {
      counts.space += 1;
    } else if (event.key === "Escape") {
      counts.escape += 1;
    } else {
      return;
    }
    event.preventDefault();
    send({});
  }

  // ------------------------------------------------------------------ start and share
  let opened = false;
  const hideChannel = () => {
    const row = rowOf(CHANNEL);
    if (row === null) return;
    const outer = row.parentElement;
    if (outer.dataset.hybridpmHidden === undefined) {
      outer.dataset.hybridpmHidden = "";
      outer.style.display = "none";
    }
    if (!opened) {
      opened = send({ open: location.search });
      if (opened) openTabs(new URLSearchParams(location.search));
    }
  };
  // ------------------------------------------------------------------ one row of tabs
  // Steps tried in turn until the row fits: no icons, then a smaller type.
  const COMPACT = "hybridpm-compact";
  const TIGHT = "hybridpm-tight";
  const sheet = document.createElement("style");
  sheet.textContent =
    `[role=tablist].${COMPACT} > [role=tab] { padding: 0 0.45em !important; }` +
    `[role=tablist].${COMPACT} > [role=tab] svg { display: none; }` +
    `[role=tablist].${TIGHT} { font-size: 0.78em !important; }` +
    `[role=tablist].${TIGHT} > [role=tab] { padding: 0 0.35em !important; }`;
  document.head.appendChild(sheet);
  const wraps = (list) => {
    const tabs = [...list.children].filter((t) => t.getAttribute("role") === "tab");
    return tabs.some((t) => t.offsetTop !== tabs[0].offsetTop);
  };
  const fitTabs = () => {
    for (const list of document.querySelectorAll("[role=tablist]")) {
      if (list.offsetParent === null) continue;
      for (const step of [COMPACT, TIGHT]) {
        if (!list.classList.contains(step) && wraps(list)) list.classList.add(step);
      }
    }
  };
  let fitting = false;
  const fitSoon = () => {
    if (fitting) return;
    fitting = true;
    requestAnimationFrame(() => {
      fitting = false;
      fitTabs();
    });
  };
  window.addEventListener("resize", () => {
    for (const list of document.querySelectorAll(`.${COMPACT}`)) list.classList.remove(COMPACT, TIGHT);
    fitSoon();
  });

  new MutationObserver(() => {
    hideChannel();
    fitSoon();
  }).observe(document.documentElement, {
    childList: true,
    subtree: true,
    attributes: true,
    attributeFilter: ["aria-selected"],
  });

  const tabNamed = (name) =>
    [...document.querySelectorAll("[role=tab]")].find((t) => t.textContent.trim() === name);
  // viser's tabs answer pointer events, not click().
  const press = (tab) => {
    for (const kind of ["pointerdown", "pointerup"]) {
      const init = { bubbles: true, cancelable: true, button: 0, pointerType: "mouse", isPrimary: true };
      tab.dispatchEvent(new PointerEvent(kind, init));
    }
  };
  function openTabs(params) {
    const names = [params.get("mode"), params.get("tab")].filter(Boolean);
    const next = () => {
      if (names.length === 0) return;
      const tab = tabNamed(names[0]);
      if (tab === undefined) return;
      names.shift();
      press(tab);
      setTimeout(next, 50);
    };
    next();
  }
  const selectedTabs = () =>
    [...document.querySelectorAll("[role=tab][aria-selected=true]")]
      .filter((t) => t.offsetParent !== null)
      .map((t) => t.textContent.trim());

  window.addEventListener(
    "click",
    (event) => {
      const button = event.target instanceof Element && event.target.closest("button");
      if (!button || button.textContent.trim() !== "Copy link") return;
      const code = rowOf(SHARE_CODE)?.querySelector("input")?.value;
      if (!code) return;
      const [mode, tab] = selectedTabs();
      const params = new URLSearchParams({ state: code });
      if (mode) params.set("mode", mode);
      if (tab) params.set("tab", tab);
      const link = `${location.origin}${location.pathname}?${params}`;
      window.hybridpmLastLink = link;
      navigator.clipboard?.writeText(link).catch(() => {});
    },
    true,
  );
})();

// 4. Pictures: viser's get_render draws the scene with a camera of its own whose clipping
//    range is fixed at 0.01 .. 1000 scene units.  The scene is in mm, so a machine a metre
//    or more across would be clipped away whole: that camera takes the view camera's range
//    instead (the one the server sets for the design, see app/views/scene.py).
(() => {
  const CAPTURE_NEAR = 0.01;
  const CAPTURE_FAR = 1000.0;
  const patch = () => {
    const view = window.__viserMutable?.camera;
    if (!view) return false;
    const proto = Object.getPrototypeOf(view);
    const original = proto.updateProjectionMatrix;
    proto.updateProjectionMatrix = function () {
      const main = window.__viserMutable?.camera;
      if (main && this !== main && this.near === CAPTURE_NEAR && this.far === CAPTURE_FAR) {
        this.near = main.near;
        this.far = main.far;
      }
      return original.call(this);
    };
    return true;
  };
  const timer = setInterval(() => patch() && clearInterval(timer), 100);
})();
