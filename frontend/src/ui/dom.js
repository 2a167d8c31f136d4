/**
 * Children as el() and setChildren() take them: nested arrays flattened to any depth,
 * null / undefined / false dropped (so `cond ? node : null` and mapped lists of lists are
 * both fine). Strings and numbers stay as they are (they become text nodes).
 */
export function flattenChildren(children) {
  const out = [];
  const walk = (list) => {
    for (const child of list) {
      if (child === null || child === undefined || child === false) continue;
      if (Array.isArray(child)) walk(child);
      else out.push(child);
    }
  };
  walk(children);
  return out;
}

const asNode = (child) => (child instanceof Node ? child : String(child));

/** Minimal element builder: el('span', {class: 'x', text: 'hi'}, child...). */
export function el(tag, props = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(props)) {
    if (value === undefined || value === null || value === false) continue;
    if (key === 'class') node.className = value;
    else if (key === 'text') node.textContent = value;
    else if (key === 'dataset') Object.assign(node.dataset, value);
    else if (key === 'style') node.style.cssText = value;
    else if (key.startsWith('on') && typeof value === 'function') node.addEventListener(key.slice(2), value);
    else if (value === true) node.setAttribute(key, '');
    else node.setAttribute(key, String(value));
  }
  for (const child of flattenChildren(children)) node.append(asNode(child));
  return node;
}

/**
 * node.replaceChildren(...) with el()'s rules: the DOM method turns a null child into the
 * text "null", so conditional children go through here.
 */
export function setChildren(node, ...children) {
  node.replaceChildren(...flattenChildren(children).map(asNode));
  return node;
}

export function badge(text) {
  return text ? el('span', { class: `badge badge-${text}`, text }) : null;
}
