// Unit tests of the page's pure modules: node --test src/advanrobot_hri/web/test/
import assert from 'node:assert/strict';
import {test} from 'node:test';

import * as v from '../js/validate.js';
import {Backoff} from '../js/ros.js';

test('operation settings refuse a journey threshold not below the twist threshold', () => {
  const r = v.operationSettings({configuration: 'C', th_twist: '1.0', th_journey: '1.0', low_battery_fraction: '0.2'});
  assert.equal(r.ok, false);
  assert.match(r.errors.th_journey, /must be below the twist threshold/);
  const good = v.operationSettings({configuration: 'B', th_twist: '2', th_journey: '0,5', low_battery_fraction: '0.2'});
  assert.deepEqual(good, {ok: true, value: {configuration: 'B', th_twist: 2, th_journey: 0.5, low_battery_fraction: 0.2}});
});

test('operation settings name a non-number and an unknown configuration', () => {
  const r = v.operationSettings({configuration: 'D', th_twist: 'abc', th_journey: '0', low_battery_fraction: '2'});
  assert.equal(r.ok, false);
  assert.match(r.errors.configuration, /A, B or C/);
  assert.match(r.errors.th_twist, /must be a number/);
  assert.match(r.errors.low_battery_fraction, /between 0.05 and 0.9/);
});

test('wifi: WPA2 passwords are 8..63 printable characters; an open network sends none', () => {
  assert.match(v.wifiSettings({ssid: 'shop', security: 'wpa2', password: 'short'}).errors.password, /8 to 63/);
  assert.match(v.wifiSettings({ssid: 'shop', security: 'wpa2', password: ''}).errors.password, /needs its password/);
  assert.equal(v.wifiSettings({ssid: 'shop', security: 'wpa2', password: ''}, {hasStoredPassword: true}).ok, true);
  assert.match(v.wifiSettings({ssid: 'x'.repeat(33), security: 'open'}).errors.ssid, /32 bytes/);
  assert.deepEqual(v.wifiSettings({ssid: 'shop', security: 'open', password: 'ignored'}).value,
    {ssid: 'shop', security: 'open', password: ''});
});

test('schedule: time as HH:MM, zones of the site, at least one zone', () => {
  const site = [{name: 'zone_1'}, {name: 'zone_2'}];
  const r = v.schedule({weekday: '7', time: '25:00', start_zone: 'zone_9', zones: []}, site);
  assert.equal(r.ok, false);
  assert.deepEqual(Object.keys(r.errors).sort(), ['start_zone', 'time', 'weekday', 'zones']);
  const good = v.schedule({weekday: '0', time: '6:30', start_zone: 'zone_1', zones: ['zone_2'], enabled: true}, site);
  assert.deepEqual(good.value, {weekday: 0, time: '06:30', start_zone: 'zone_1', zones: ['zone_2'], enabled: true});
});

test('inventory zones must be selected and mapped', () => {
  const site = [{name: 'zone_1', mapped: true}, {name: 'zone_2', mapped: false}];
  assert.match(v.inventoryZones([], site).error, /at least one zone/);
  assert.match(v.inventoryZones(['zone_1', 'zone_2'], site).error, /Not mapped yet: zone_2/);
  assert.equal(v.inventoryZones(['zone_1'], site).ok, true);
  assert.deepEqual(v.zonesFrom(site, 'zone_2').map((z) => z.name), ['zone_2']);
});

test('backoff grows to its cap and resets', () => {
  const b = new Backoff({initialMs: 100, maxMs: 1000, factor: 2, jitter: 0});
  assert.deepEqual([b.next(), b.next(), b.next(), b.next(), b.next()], [100, 200, 400, 800, 1000]);
  b.reset();
  assert.equal(b.next(), 100);
});
