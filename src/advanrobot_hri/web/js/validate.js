// Validation of every form of the page. Each validator returns {ok: true, value} or {ok: false, error}, where
// the error says what is wrong and what to enter instead. The server validates again; these give the message
// before a round trip.

const ok = (value) => ({ok: true, value});
const bad = (error) => ({ok: false, error});

export function username(text) {
  const v = String(text ?? '').trim();
  if (!v) return bad('Enter your user name.');
  if (v.length > 64) return bad('The user name is at most 64 characters.');
  return ok(v);
}

export function password(text) {
  const v = String(text ?? '');
  if (!v) return bad('Enter your password.');
  if (v.length > 256) return bad('The password is at most 256 characters.');
  return ok(v);
}

/** A finite number in [min, max]; `what` names the field in the message. */
export function number(text, {what, min = -Infinity, max = Infinity, unit = ''}) {
  const raw = String(text ?? '').trim().replace(',', '.');
  if (!raw) return bad(`Enter ${what}.`);
  const v = Number(raw);
  const range = `${min}${unit ? ' ' + unit : ''} and ${max}${unit ? ' ' + unit : ''}`;
  if (!Number.isFinite(v)) return bad(`${what} must be a number between ${range}; got "${raw}".`);
  if (v < min || v > max) return bad(`${what} must be between ${range}; got ${v}.`);
  return ok(v);
}

/** Operation parameters (contract: configuration A|B|C, th_journey < th_twist, fractions in 0..1). */
export function operationSettings(form) {
  const errors = {};
  const value = {};
  if (!['A', 'B', 'C'].includes(form.configuration)) errors.configuration = 'Choose configuration A, B or C.';
  else value.configuration = form.configuration;
  const twist = number(form.th_twist, {what: 'The twist threshold', min: 0, max: 100, unit: 'items/s'});
  const journey = number(form.th_journey, {what: 'The journey threshold', min: 0, max: 100, unit: 'items/s'});
  const low = number(form.low_battery_fraction, {what: 'The low-battery level', min: 0.05, max: 0.9});
  if (twist.ok) value.th_twist = twist.value; else errors.th_twist = twist.error;
  if (journey.ok) value.th_journey = journey.value; else errors.th_journey = journey.error;
  if (low.ok) value.low_battery_fraction = low.value; else errors.low_battery_fraction = low.error;
  if (twist.ok && journey.ok && !(journey.value < twist.value)) {
    errors.th_journey = `The journey threshold (${journey.value}) must be below the twist threshold ` +
      `(${twist.value}), or the control would switch back and forth (Algorithm 2).`;
  }
  return Object.keys(errors).length ? {ok: false, errors} : {ok: true, value};
}

/** Wi-Fi: SSID 1..32 bytes; WPA2 passphrase 8..63 printable ASCII (IEEE 802.11i), or keep the stored one. */
export function wifiSettings(form, {hasStoredPassword = false} = {}) {
  const errors = {};
  const ssid = String(form.ssid ?? '');
  const bytes = new TextEncoder().encode(ssid).length;
  if (!ssid.trim()) errors.ssid = 'Enter the network name (SSID).';
  else if (bytes > 32) errors.ssid = `The network name is at most 32 bytes; this one has ${bytes}.`;
  if (!['wpa2', 'open'].includes(form.security)) errors.security = 'Choose WPA2 or open.';
  const pw = String(form.password ?? '');
  const value = {ssid, security: form.security};
  if (form.security === 'wpa2') {
    if (!pw && !hasStoredPassword) errors.password = 'A WPA2 network needs its password (8 to 63 characters).';
    else if (pw && (pw.length < 8 || pw.length > 63)) {
      errors.password = `A WPA2 password has 8 to 63 characters; this one has ${pw.length}.`;
    } else if (pw && !/^[\x20-\x7e]+$/.test(pw)) {
      errors.password = 'A WPA2 password uses printable ASCII characters only (no accents or emoji).';
    }
    if (pw) value.password = pw;
  } else {
    value.password = '';
  }
  return Object.keys(errors).length ? {ok: false, errors} : {ok: true, value};
}

/** A weekly schedule entry (contract: weekday 0-6 Monday first, time HH:MM, start zone, zones). */
export function schedule(form, siteZones) {
  const errors = {};
  const weekday = Number(form.weekday);
  if (!Number.isInteger(weekday) || weekday < 0 || weekday > 6) errors.weekday = 'Choose a day of the week.';
  const time = String(form.time ?? '').trim();
  const m = /^(\d{1,2}):(\d{2})$/.exec(time);
  if (!m || Number(m[1]) > 23 || Number(m[2]) > 59) errors.time = 'Enter the time as HH:MM, 00:00 to 23:59.';
  const names = (siteZones || []).map((z) => z.name);
  if (!form.start_zone) errors.start_zone = 'Choose the zone where the robot will stand.';
  else if (names.length && !names.includes(form.start_zone)) {
    errors.start_zone = `Zone "${form.start_zone}" is not in the site.`;
  }
  const zones = form.zones || [];
  if (!zones.length) errors.zones = 'Select at least one zone to inventory.';
  const unknown = zones.filter((z) => names.length && !names.includes(z));
  if (unknown.length) errors.zones = `Not in the site: ${unknown.join(', ')}.`;
  if (Object.keys(errors).length) return {ok: false, errors};
  const hhmm = `${m[1].padStart(2, '0')}:${m[2]}`;
  return ok({weekday, time: hhmm, start_zone: form.start_zone, zones: [...zones], enabled: Boolean(form.enabled)});
}

/** Zones of an inventory: at least one, each mapped (a zone is inventoried along its recorded waypoints). */
export function inventoryZones(selected, siteZones) {
  if (!selected.length) return bad('Select at least one zone to inventory; unselected zones are only crossed.');
  const byName = new Map((siteZones || []).map((z) => [z.name, z]));
  const unmapped = selected.filter((z) => byName.has(z) && !byName.get(z).mapped);
  if (unmapped.length) {
    return bad(`Not mapped yet: ${unmapped.join(', ')}. Run a Recognition of these zones first.`);
  }
  return ok(selected);
}

/** The zones of a mission from the start zone on, in site order (a mission goes forward, zone after zone). */
export function zonesFrom(siteZones, startZone) {
  const names = (siteZones || []).map((z) => z.name);
  const i = names.indexOf(startZone);
  return i < 0 ? [] : siteZones.slice(i);
}
